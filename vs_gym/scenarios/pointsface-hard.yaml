# Hard PointsFace tier: starts anywhere in seed 000's visible set V' (SPEC I.2, FIX-000-1), at close range and
# near the image border, with any relative rotation that keeps the face visible (uniform on SO(3), rejected
# outside V'). Everything else is inherited from pointsface.yaml, so the tiers cannot drift apart.
name: pointsface-hard
base: pointsface
description: PointsFace from anywhere in V' (depth 0.2-0.45 m, any rotation, 10 px margin).
initial:
  sampler: visible_set
  depth: [0.2, 0.45]          # target origin depth (m); V's cone apex is at 0.17 m for this camera and face
  max_rotation_deg: 180       # relative rotation to the goal camera, any axis
  min_margin_px: 10.0
  admissible: true
