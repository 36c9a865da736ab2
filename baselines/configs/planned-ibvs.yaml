# Tuned default gains of the analytic policy, per env id and robot: written by `vs-gym tune`
# (agents/bench/tune.py); baselines.make uses `kwargs` by default (explicit kwargs override).
vs_gym/CirclePoint-v2:
  free:
    kwargs:
      lambda1: 0.05
      lambda2: 0.5
    tuned:
      date: '2026-12-17'
      episodes: 20
      grid:
        lambda1:
        - 0.05
        - 0.1
        - 0.2
        - 0.3
        lambda2:
        - 0.06
        - 0.12
        - 0.2
        - 0.3
        - 0.5
      median_time_to_success_s: 1.125
      seeds:
      - 100000
      - 100019
      success_pct: 100.0
  panda:
    kwargs:
      lambda1: 0.3
      lambda2: 0.5
    tuned:
      date: '2026-12-17'
      episodes: 20
      grid:
        lambda1:
        - 0.05
        - 0.1
        - 0.2
        - 0.3
        lambda2:
        - 0.06
        - 0.12
        - 0.2
        - 0.3
        - 0.5
      median_time_to_success_s: 1.125
      seeds:
      - 100000
      - 100019
      success_pct: 100.0
vs_gym/ThreeSpheres-v2:
  free:
    kwargs:
      lambda1: 0.05
      lambda2: 0.5
    tiers:
      robust:
        kwargs:
          lambda1: 0.05
          lambda2: 0.2
          settle_px: 2
          settle_scale: 0.01
        tuned:
          date: '2026-12-25'
          episodes: 20
          grid:
            lambda1:
            - 0.05
            - 0.1
            - 0.2
            lambda2:
            - 0.2
            - 0.5
            settle_px:
            - 2
            settle_scale:
            - 0.01
            - 0.03
            - 1
          median_time_to_success_s: 2.5
          seeds:
          - 100000
          - 100019
          success_pct: 5.0
    tuned:
      date: '2026-12-17'
      episodes: 20
      grid:
        lambda1:
        - 0.05
        - 0.1
        - 0.2
        - 0.3
        lambda2:
        - 0.06
        - 0.12
        - 0.2
        - 0.3
        - 0.5
      median_time_to_success_s: 1.0
      seeds:
      - 100000
      - 100019
      success_pct: 100.0
  panda:
    kwargs:
      lambda1: 0.2
      lambda2: 0.5
    tuned:
      date: '2026-12-17'
      episodes: 20
      grid:
        lambda1:
        - 0.05
        - 0.1
        - 0.2
        - 0.3
        lambda2:
        - 0.06
        - 0.12
        - 0.2
        - 0.3
        - 0.5
      median_time_to_success_s: 1.0
      seeds:
      - 100000
      - 100019
      success_pct: 100.0
