# Fixed evaluation set: ThreeSpheres with the free camera.
name: threespheres-free-easy
description: Three spheres, free camera, 50 seeded starts from the scenario's initial ranges.
env_id: vs_gym/ThreeSpheres-v2
env_kwargs: {robot: free}
seed: 3000
episodes: 50
