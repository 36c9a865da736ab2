# Occluded tier: obstacles between camera and target (scenario pointsface-occluded).
name: pointsface-free-occluded
description: PointsFace, free camera, 50 seeded starts with posts between camera and target.
env_id: vs_gym/PointsFace-v1
env_kwargs: {robot: free, scenario: pointsface-occluded}
seed: 1000
episodes: 50
