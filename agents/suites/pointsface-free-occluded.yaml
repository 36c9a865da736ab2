# Occluded tier v2 (docs/visibility-planner.md, 'Tier'): one cube between camera and target (scenario pointsface-occluded);
# 50 explicit starts, each with a certificate (constant-twist waypoints re-checked on load), selected by
# benchmarks/select_occluded_starts.py: in every five, three where plain IBVS loses the target behind the cube, two it solves.
name: pointsface-free-occluded
description: PointsFace, free camera, a cube between camera and target; 50 certified starts (IBVS occluded on 60 %).
env_id: vs_gym/PointsFace-v2
env_kwargs: {robot: free, scenario: pointsface-occluded}
starts: starts/pointsface-free-occluded.json
seed: 1000
