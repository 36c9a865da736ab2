# Unselected tier: the first 50 seeded starts of the wide scenario circlepoint-hard, the candidate distribution the hard
# tier selects from (benchmarks/select_hard_starts.py), with no selection at all: the numbers beside the hard tier's
# that no selection rule shaped.
name: circlepoint-free-wide
description: CirclePoint, free camera, 50 unselected seeded starts of the wide scenario circlepoint-hard.
env_id: vs_gym/CirclePoint-v2
env_kwargs: {robot: free, scenario: circlepoint-hard}
tier: wide
seed: 1000
episodes: 50
