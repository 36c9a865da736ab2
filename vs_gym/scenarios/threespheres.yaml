# Three balls (seed paper 001, section 4.2 numbers; AMB-001-12: O3 x = 128.5265 mm). Image 2u x 2v = 658 x 492
# as in the paper (SPEC II.14; at 640 x 480 the third ball would sit 5 px from the border in the goal image).
# Target frame = the goal camera frame's axes, origin at the mean of the three centres (0.0349758, -0.0138088, 0.3904747).
name: threespheres
description: Three balls of radius 2 cm seen by the paper's camera (f = 851.77 px).
target:
  kind: spheres
  centers: [[-0.0099575, 0.0138083, -0.0456340], [-0.0835932, 0.0113947, 0.0217237], [0.0935507, -0.0252029, 0.0239102]]
  radii: [0.02, 0.02, 0.02]
body:
  shape: spheres_on_posts
camera: {fx: 851.76868, fy: 851.76868, cx: 329.0, cy: 246.0, width: 658, height: 492, near: 0.01, far: 5.0}
goal_pose: {translation: [0.0349758, -0.0138088, 0.3904747], rpy: [0.0, 0.0, 0.0]}
initial:
  translation: [[-0.05, 0.05], [-0.05, 0.05], [-0.05, 0.10]]
  rpy: [[-0.15, 0.15], [-0.15, 0.15], [-0.6, 0.6]]
  min_margin_px: 10.0
dt: 0.05
max_linear_speed: 0.2
max_angular_speed: 1.0
success_threshold_px: 2.0
success_hold_steps: 10        # success = inside the threshold for 10 consecutive steps (0.5 s): crossing the goal never counts
fov_margin_px: 0.0
max_episode_steps: 200
reward_scale_px: 200.0     # dense reward -min(err_px / 200, 1): typical starts are 100-250 px away
failure_penalty: 100.0    # > 1/(1 - gamma) for gamma <= 0.99: leaving the view is always worse than staying
world:
  target_pose: {translation: [0.5, 0.0, 0.07], rpy: [3.141592653589793, 0.0, 0.0]}
  table_height: 0.0
colors:
  spheres: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
