# Occluded tier: obstacles between camera and target (scenario circlepoint-occluded).
name: circlepoint-free-occluded
description: CirclePoint, free camera, 50 seeded starts with posts between camera and target.
env_id: vs_gym/CirclePoint-v1
env_kwargs: {robot: free, scenario: circlepoint-occluded}
seed: 1000
episodes: 50
