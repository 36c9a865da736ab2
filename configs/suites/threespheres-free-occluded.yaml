# Occluded tier: obstacles between camera and target (scenario threespheres-occluded).
name: threespheres-free-occluded
description: ThreeSpheres, free camera, 50 seeded starts with posts between camera and target.
env_id: vs_gym/ThreeSpheres-v1
env_kwargs: {robot: free, scenario: threespheres-occluded}
seed: 1000
episodes: 50
