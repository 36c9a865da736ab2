# Four coplanar points on one face of a box (seed paper 000). Units: metres, radians, pixels.
name: pointsface
description: Four coplanar points on the top face of a box; camera 640x480 with a horizontal half-FOV of 0.45 rad.
target:
  kind: points            # target frame: origin at the face centre, z = face normal pointing INTO the box
  points: [[-0.04, -0.04, 0.0], [0.04, -0.04, 0.0], [0.04, 0.04, 0.0], [-0.04, 0.04, 0.0]]
body:                     # the physical body (PyBullet only; not part of the controller's model)
  shape: box
  size: [0.12, 0.12, 0.06]   # extends along +z (into the body) from the face
camera: {fx: 663.6, fy: 663.6, cx: 319.5, cy: 239.5, width: 640, height: 480, near: 0.01, far: 5.0}
goal_pose: {translation: [0.0, 0.0, 0.35], rpy: [0.0, 0.0, 0.0]}   # cTo* (target in the goal camera frame)
initial:                  # camera offset from the goal camera, in the goal camera frame, sampled uniformly
  translation: [[-0.08, 0.08], [-0.08, 0.08], [-0.10, 0.15]]
  rpy: [[-0.25, 0.25], [-0.25, 0.25], [-0.8, 0.8]]
  min_margin_px: 10.0     # sampled starts keep every feature this far inside the image
  admissible: true        # and lie in seed 000's modelled visible set V' (SPEC I.2, FIX-000-1), the NF's domain
dt: 0.05
max_linear_speed: 0.2
max_angular_speed: 1.0
success_threshold_px: 2.0
success_hold_steps: 10        # success = inside the threshold for 10 consecutive steps (0.5 s): crossing the goal never counts
fov_margin_px: 0.0
max_episode_steps: 200
reward_scale_px: 200.0     # dense reward -min(err_px / 200, 1): typical starts are 100-250 px away
failure_penalty: 100.0    # > 1/(1 - gamma) for gamma <= 0.99: leaving the view is always worse than staying
world:                    # Panda scene: table top at z = 0, arm base at the origin
  target_pose: {translation: [0.5, 0.0, 0.06], rpy: [3.141592653589793, 0.0, 0.0]}
  table_height: 0.0
colors:                   # point colours in the rendered image (correspondence by colour)
  points: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 0.0]]
