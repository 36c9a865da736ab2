# Occluded tier v2 (docs/visibility-planner.md, 'Tier'): one cube between camera and target (scenario circlepoint-occluded);
# 50 explicit starts, each with a certificate (constant-twist waypoints re-checked on load), selected by
# benchmarks/select_occluded_starts.py: in every five, three where plain IBVS loses the target behind the cube, two it solves.
name: circlepoint-free-occluded
description: CirclePoint, free camera, a cube between camera and target; 50 certified starts (IBVS occluded on 60 %).
env_id: vs_gym/CirclePoint-v2
env_kwargs: {robot: free, scenario: circlepoint-occluded}
starts: starts/circlepoint-free-occluded.json
seed: 1000
