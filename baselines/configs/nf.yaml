# Tuned default gains of the analytic policy, per env id and robot: written by `vs-gym tune`
# (agents/bench/tune.py); baselines.make uses `kwargs` by default (explicit kwargs override).
vs_gym/PointsFace-v2:
  free:
    kwargs:
      gain: 16
    tiers:
      robust:
        kwargs:
          gain: 1
          settle_px: 2
          settle_scale: 0.01
        tuned:
          date: '2026-12-25'
          episodes: 20
          grid:
            gain:
            - 1
            - 2
            - 4
            - 8
            - 16
            - 32
            settle_px:
            - 2
            settle_scale:
            - 0.01
            - 0.03
            - 1
          median_time_to_success_s: 4.1
          seeds:
          - 100000
          - 100019
          success_pct: 5.0
    tuned:
      date: '2026-12-17'
      episodes: 20
      grid:
        gain:
        - 0.5
        - 1
        - 2
        - 4
        - 8
        - 12
        - 16
        - 24
        - 32
        - 48
      median_time_to_success_s: 1.0
      seeds:
      - 100000
      - 100019
      success_pct: 100.0
  panda:
    kwargs:
      gain: 16
    tuned:
      date: '2026-12-17'
      episodes: 20
      grid:
        gain:
        - 0.5
        - 1
        - 2
        - 4
        - 8
        - 12
        - 16
        - 24
        - 32
        - 48
      median_time_to_success_s: 1.0
      seeds:
      - 100000
      - 100019
      success_pct: 100.0
