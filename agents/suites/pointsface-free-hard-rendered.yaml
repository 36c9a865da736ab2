# The starts of pointsface-free-hard with features measured from the rendered image (feature_source=rendered).
name: pointsface-free-hard-rendered
description: Four coplanar points, free camera, 50 seeded starts anywhere in V' (depth 0.2-0.45 m, any rotation). Features measured from the rendered image.
env_id: vs_gym/PointsFace-v2
env_kwargs: {robot: free, scenario: pointsface-hard, feature_source: rendered}
seed: 1000
episodes: 50
