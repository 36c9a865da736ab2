# Options of the visibility planner (docs/visibility-planner.md): the plain ones are not tuned by `vs-gym tune`,
# the same for every env; its final IBVS takes the shipped IBVS gains of the env (ibvs.yaml), on CirclePoint with a
# truncated pseudo-inverse (rcond 0.01: at the goal its interaction matrix has rank 4, and the plain pseudo-inverse
# turns the float32 rounding of the features into full-speed chatter that never settles). The robust tier's
# (`tiers: robust`) come from `vs-gym tune --tier robust` (benchmarks/tune_baselines.sh). baselines.make passes
# `kwargs`.
vs_gym/CirclePoint-v2:
  free:
    kwargs:
      clearance_m: 0.005
      clearance_px: 4.0
      gain: 0.5
      ibvs:
        gain: 4
        rcond: 0.01
      n_candidates: 200
      probe_steps: 4
      speed_fraction: 0.8
    tiers:
      robust:
        kwargs:
          ibvs: &id001
            gain: 4
            rcond: 0.01
          settle_px: 2
          settle_scale: 0.01
        tuned:
          date: '2026-12-25'
          episodes: 20
          grid:
            ibvs:
            - gain: 1
              rcond: 0.01
            - gain: 2
              rcond: 0.01
            - *id001
            settle_px:
            - 2
            settle_scale:
            - 0.01
            - 0.03
            - 1
          median_time_to_success_s: 1.575
          seeds:
          - 100000
          - 100019
          success_pct: 40.0
vs_gym/PointsFace-v2:
  free:
    kwargs:
      clearance_m: 0.005
      clearance_px: 4.0
      gain: 0.5
      n_candidates: 200
      speed_fraction: 0.8
    tiers:
      robust:
        kwargs:
          ibvs: &id002
            gain: 8
          settle_px: 2
          settle_scale: 0.01
        tuned:
          date: '2026-12-25'
          episodes: 20
          grid:
            ibvs:
            - gain: 2
            - gain: 4
            - *id002
            - gain: 16
            settle_px:
            - 2
            settle_scale:
            - 0.01
            - 0.03
            - 1
          median_time_to_success_s: 1.5
          seeds:
          - 100000
          - 100019
          success_pct: 100.0
vs_gym/ThreeSpheres-v2:
  free:
    kwargs:
      clearance_m: 0.005
      clearance_px: 4.0
      gain: 0.5
      n_candidates: 200
      speed_fraction: 0.8
    tiers:
      robust:
        kwargs:
          ibvs: &id003
            gain: 8
          settle_px: 2
          settle_scale: 0.01
        tuned:
          date: '2026-12-25'
          episodes: 20
          grid:
            ibvs:
            - gain: 2
            - gain: 4
            - *id003
            - gain: 24
            settle_px:
            - 2
            settle_scale:
            - 0.01
            - 0.03
            - 1
          median_time_to_success_s: 1.45
          seeds:
          - 100000
          - 100019
          success_pct: 85.0
