# Unselected tier: the first 50 seeded starts of the wide scenario threespheres-hard, the candidate distribution the hard
# tier selects from (benchmarks/select_hard_starts.py), with no selection at all: the numbers beside the hard tier's
# that no selection rule shaped.
name: threespheres-free-wide
description: ThreeSpheres, free camera, 50 unselected seeded starts of the wide scenario threespheres-hard.
env_id: vs_gym/ThreeSpheres-v2
env_kwargs: {robot: free, scenario: threespheres-hard}
tier: wide
seed: 1000
episodes: 50
