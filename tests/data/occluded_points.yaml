# PointsFace with a small grey plate floating 10 cm above the face (target frame, -z points to the camera).
# From the goal camera (straight above the face centre) every point is in view; once the camera has moved about
# 6 cm along +x the plate lies on the line of sight of point 0 (x = y = -0.04) and hides its whole marker.
name: occluded_points
description: PointsFace with an occluder that hides point 0 after a sideways move of the camera.
target:
  kind: points
  points: [[-0.04, -0.04, 0.0], [0.04, -0.04, 0.0], [0.04, 0.04, 0.0], [-0.04, 0.04, 0.0]]
body:
  shape: box
  size: [0.12, 0.12, 0.06]
camera: {fx: 663.6, fy: 663.6, cx: 319.5, cy: 239.5, width: 640, height: 480, near: 0.01, far: 5.0}
goal_pose: {translation: [0.0, 0.0, 0.35], rpy: [0.0, 0.0, 0.0]}
initial:
  translation: [[-0.01, 0.01], [-0.01, 0.01], [-0.01, 0.01]]
  rpy: [[-0.05, 0.05], [-0.05, 0.05], [-0.05, 0.05]]
  min_margin_px: 10.0
dt: 0.05
max_linear_speed: 0.2
max_angular_speed: 1.0
success_threshold_px: 0.01
fov_margin_px: 0.0
max_episode_steps: 200
reward_scale_px: 100.0
failure_penalty: 50.0
world:
  target_pose: {translation: [0.5, 0.0, 0.06], rpy: [3.141592653589793, 0.0, 0.0]}
  table_height: 0.0
obstacles:
  - {shape: box, position: [-0.0114, -0.0286, -0.1], size: [0.02, 0.02, 0.01], rgba: [0.5, 0.5, 0.5, 1.0]}
colors:
  points: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 0.0]]
