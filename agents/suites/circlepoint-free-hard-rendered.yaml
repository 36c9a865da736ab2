# The starts of circlepoint-free-hard with features measured from the rendered image (feature_source=rendered).
name: circlepoint-free-hard-rendered
description: CirclePoint, free camera, 50 planner-selected starts (b = 0 leaves the image in 60 %, all certified). Features measured from the rendered image.
env_id: vs_gym/CirclePoint-v2
env_kwargs: {robot: free, scenario: circlepoint-hard, feature_source: rendered}
starts: starts/circlepoint-free-hard.json
seed: 1000
