# Occluded tier on the Panda: the posts of threespheres-occluded are collision bodies for the arm and the camera.
name: threespheres-panda-occluded
description: ThreeSpheres, Panda arm, 50 seeded reachable starts with posts between camera and target (uncertified, no certificate covers the arm).
env_id: vs_gym/ThreeSpheres-v2
env_kwargs: {robot: panda, scenario: threespheres-occluded}
seed: 1000
episodes: 50
