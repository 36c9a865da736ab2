# Options of the visibility planner (docs/visibility-planner.md): not tuned by `vs-gym tune`, the same for every
# env; its final IBVS takes the shipped IBVS gains of the env (ibvs.yaml), on CirclePoint with a truncated
# pseudo-inverse (rcond 0.01: at the goal its interaction matrix has rank 4, and the plain pseudo-inverse turns the
# float32 rounding of the features into full-speed chatter that never settles). baselines.make passes `kwargs`.
vs_gym/PointsFace-v2:
  free:
    kwargs: {gain: 0.5, speed_fraction: 0.8, clearance_m: 0.005, clearance_px: 4.0, n_candidates: 200}
vs_gym/CirclePoint-v2:
  free:
    kwargs: {gain: 0.5, speed_fraction: 0.8, clearance_m: 0.005, clearance_px: 4.0, n_candidates: 200,
             probe_steps: 4, ibvs: {gain: 4, rcond: 0.01}}
vs_gym/ThreeSpheres-v2:
  free:
    kwargs: {gain: 0.5, speed_fraction: 0.8, clearance_m: 0.005, clearance_px: 4.0, n_candidates: 200}
