# Hard CirclePoint tier, candidate distribution: the circle anywhere in the image at 0.15-0.45 m, rotated up to
# 70 degrees from the goal camera (everything else inherited from circlepoint.yaml). The hard suite does not sample
# from it at reset: benchmarks/select_hard_starts.py draws candidates from it and keeps those where seed 001's
# straight plan with b = 0 leaves the image and the optimised plan is certified (g* > 0), shipped as explicit
# starts (agents/suites/starts/circlepoint-free-hard.json) with seed 001's Fig. 3 set-up first.
name: circlepoint-hard
base: circlepoint
description: CirclePoint from anywhere in the image, 0.15-0.45 m, rotations up to 70 deg (planner-selected tier).
initial:
  sampler: visible_set
  depth: [0.15, 0.45]
  max_rotation_deg: 70
  min_margin_px: 10.0
