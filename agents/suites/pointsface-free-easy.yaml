# Fixed evaluation set: PointsFace with the free camera. Starts are the env's own samples after reset(seed=seed+i).
name: pointsface-free-easy
description: Four coplanar points, free camera, 50 seeded starts from the scenario's initial ranges.
env_id: vs_gym/PointsFace-v2
env_kwargs: {robot: free}
seed: 1000
episodes: 50
