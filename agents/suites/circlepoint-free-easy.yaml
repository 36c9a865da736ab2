# Fixed evaluation set: CirclePoint (circle + marker point) with the free camera.
name: circlepoint-free-easy
description: Circle with a marker point, free camera, 50 seeded starts from the scenario's initial ranges.
env_id: vs_gym/CirclePoint-v2
env_kwargs: {robot: free}
seed: 2000
episodes: 50
