# Occluded tier for ThreeSpheres: the posts of threespheres-occluded, and explicit starts selected by
# benchmarks/select_occluded_starts.py: 15 of 50 where the balls hide one another on the direct path to the goal (from
# the wide threespheres-hard distribution), the others the scenario's own starts (posts only).
name: threespheres-free-occluded
description: ThreeSpheres, free camera, posts between camera and balls; 15 of 50 starts with balls hiding one another on the direct path.
env_id: vs_gym/ThreeSpheres-v1
env_kwargs: {robot: free, scenario: threespheres-occluded}
starts: starts/threespheres-free-occluded.json
seed: 1000
