# Easy tier on the eye-in-hand Panda: the scenario's own starts, reachable by the arm (IK, joint limits) without
# collision; the table, the target and the obstacles are collision bodies.
name: circlepoint-panda-easy
description: CirclePoint, Panda arm, 50 seeded reachable starts from the scenario's initial ranges.
env_id: vs_gym/CirclePoint-v2
env_kwargs: {robot: panda}
seed: 1000
episodes: 50
