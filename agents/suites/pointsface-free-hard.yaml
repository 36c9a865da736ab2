# Hard PointsFace tier (seed 000's claim): starts anywhere in V' with any rotation (scenario pointsface-hard).
name: pointsface-free-hard
description: Four coplanar points, free camera, 50 seeded starts anywhere in V' (depth 0.2-0.45 m, any rotation).
env_id: vs_gym/PointsFace-v2
env_kwargs: {robot: free, scenario: pointsface-hard}
seed: 1000
episodes: 50
