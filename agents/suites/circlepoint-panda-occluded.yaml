# Occluded tier on the Panda: the posts of circlepoint-occluded are collision bodies for the arm and the camera.
name: circlepoint-panda-occluded
description: CirclePoint, Panda arm, 50 seeded reachable starts with posts between camera and target (uncertified, no certificate covers the arm).
env_id: vs_gym/CirclePoint-v2
env_kwargs: {robot: panda, scenario: circlepoint-occluded}
seed: 1000
episodes: 50
