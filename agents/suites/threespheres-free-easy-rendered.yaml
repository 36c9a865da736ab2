# Fixed evaluation set: the threespheres-free-easy starts (same seed), with features measured from the rendered image.
name: threespheres-free-easy-rendered
description: Three spheres, free camera, 50 seeded starts from the scenario's initial ranges; features measured from the rendered image (feature_source=rendered).
env_id: vs_gym/ThreeSpheres-v2
env_kwargs: {robot: free, feature_source: rendered}
seed: 3000
episodes: 50
