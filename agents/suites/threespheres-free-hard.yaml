# Planner-selected hard tier (seed 001's claim): explicit starts chosen by benchmarks/select_hard_starts.py from
# the wide scenario threespheres-hard (seed 001's straight plan with b = 0 leaves the image in 60 %, the optimised plan is
# certified in all); the paper's set-up is the first start.
name: threespheres-free-hard
description: ThreeSpheres, free camera, 50 planner-selected starts (b = 0 leaves the image in 60 %, all certified).
env_id: vs_gym/ThreeSpheres-v2
env_kwargs: {robot: free, scenario: threespheres-hard}
starts: starts/threespheres-free-hard.json
seed: 1000
