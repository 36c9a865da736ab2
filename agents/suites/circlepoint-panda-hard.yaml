# Planner-selected hard tier on the Panda: starts chosen by benchmarks/select_hard_starts.py --robot panda from the
# wide scenario circlepoint-hard among those the arm reaches (b = 0 leaves the image in 60 %, the optimised plan certified).
name: circlepoint-panda-hard
description: CirclePoint, Panda arm, 50 planner-selected reachable starts.
env_id: vs_gym/CirclePoint-v2
env_kwargs: {robot: panda, scenario: circlepoint-hard}
starts: starts/circlepoint-panda-hard.json
seed: 1000
