# Occluded threespheres tier (v2, docs/visibility-planner.md 'Tier'): one cube between camera and target at 0.75 of the goal depth
# from the target, beside the goal view's lines of sight (benchmarks/select_occluded_starts.py cube_placement): its
# shadow lies beside the goal, straight-ish camera paths from beyond it lose the target behind it, a detour exists.
# Obstacles are in the target frame; they are in the simulation scene (the arm and the free camera's 2 cm ball collide
# with them), the render scene and the visibility test.
name: threespheres-occluded
base: threespheres
description: threespheres with obstacles between camera and target (occluded tier v2).
initial:
  translation: [[-0.06, 0.06], [-0.06, 0.06], [-0.05, 0.10]]
  rpy: [[-0.15, 0.15], [-0.15, 0.15], [-0.6, 0.6]]
  min_margin_px: 10.0
obstacles:
  - {shape: box, position: [0.0316, 0.0138, -0.2929], size: [0.02, 0.02, 0.02], rgba: [0.8, 0.2, 0.2, 1.0]}
