# Occluded tier on the Panda: the posts of pointsface-occluded are collision bodies for the arm and the camera.
name: pointsface-panda-occluded
description: PointsFace, Panda arm, 50 seeded reachable starts with posts between camera and target (uncertified, no certificate covers the arm).
env_id: vs_gym/PointsFace-v2
env_kwargs: {robot: panda, scenario: pointsface-occluded}
seed: 1000
episodes: 50
