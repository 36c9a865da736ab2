# Fixed evaluation set: the circlepoint-free-easy starts (same seed), with features measured from the rendered image.
name: circlepoint-free-easy-rendered
description: Circle with a marker point, free camera, 50 seeded starts from the scenario's initial ranges; features measured from the rendered image (feature_source=rendered).
env_id: vs_gym/CirclePoint-v2
env_kwargs: {robot: free, feature_source: rendered}
seed: 2000
episodes: 50
