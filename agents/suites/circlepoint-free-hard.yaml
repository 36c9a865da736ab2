# Planner-selected hard tier (seed 001's claim): explicit starts chosen by benchmarks/select_hard_starts.py from
# the wide scenario circlepoint-hard (seed 001's straight plan with b = 0 leaves the image in 60 %, the optimised plan is
# certified in all); the paper's set-up is the first start.
name: circlepoint-free-hard
description: CirclePoint, free camera, 50 planner-selected starts (b = 0 leaves the image in 60 %, all certified).
env_id: vs_gym/CirclePoint-v2
env_kwargs: {robot: free, scenario: circlepoint-hard}
starts: starts/circlepoint-free-hard.json
seed: 1000
