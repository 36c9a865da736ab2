# Hard PointsFace tier on the Panda: starts anywhere in V' with any rotation that the arm reaches without collision.
name: pointsface-panda-hard
description: Four coplanar points, Panda arm, 50 seeded reachable starts anywhere in V' (depth 0.2-0.45 m, any rotation).
env_id: vs_gym/PointsFace-v2
env_kwargs: {robot: panda, scenario: pointsface-hard}
seed: 1000
episodes: 50
