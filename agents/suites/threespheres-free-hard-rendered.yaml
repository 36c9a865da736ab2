# The starts of threespheres-free-hard with features measured from the rendered image (feature_source=rendered).
name: threespheres-free-hard-rendered
description: ThreeSpheres, free camera, 50 planner-selected starts (b = 0 leaves the image in 60 %, all certified). Features measured from the rendered image.
env_id: vs_gym/ThreeSpheres-v2
env_kwargs: {robot: free, scenario: threespheres-hard, feature_source: rendered}
starts: starts/threespheres-free-hard.json
seed: 1000
