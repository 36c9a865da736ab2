# Hard ThreeSpheres tier, candidate distribution: the balls' origin anywhere in the image at 0.25-0.6 m, rotated
# up to 90 degrees from the goal camera (everything else inherited from threespheres.yaml). The hard suite does
# not sample from it at reset: benchmarks/select_hard_starts.py keeps the candidates where seed 001's straight
# plan with b = 0 leaves the image, the optimised plan is certified (g* > 0) and no ball hides another along it,
# shipped as explicit starts (agents/suites/starts/threespheres-free-hard.json) with seed 001's Fig. 5 set-up first.
name: threespheres-hard
base: threespheres
description: ThreeSpheres from anywhere in the image, 0.25-0.6 m, rotations up to 90 deg (planner-selected tier).
initial:
  sampler: visible_set
  depth: [0.25, 0.6]
  max_rotation_deg: 90
  min_margin_px: 10.0
