# Fixed evaluation set: the pointsface-free-easy starts (same seed), with features measured from the rendered image.
name: pointsface-free-easy-rendered
description: Four coplanar points, free camera, 50 seeded starts from the scenario's initial ranges; features measured from the rendered image (feature_source=rendered).
env_id: vs_gym/PointsFace-v2
env_kwargs: {robot: free, feature_source: rendered}
seed: 1000
episodes: 50
