# Planner-selected hard tier on the Panda: starts chosen by benchmarks/select_hard_starts.py --robot panda from the
# wide scenario threespheres-hard among those the arm reaches (b = 0 leaves the image in 60 %, the optimised plan certified).
name: threespheres-panda-hard
description: ThreeSpheres, Panda arm, 50 planner-selected reachable starts.
env_id: vs_gym/ThreeSpheres-v2
env_kwargs: {robot: panda, scenario: threespheres-hard}
starts: starts/threespheres-panda-hard.json
seed: 1000
