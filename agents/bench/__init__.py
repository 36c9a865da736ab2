"""The benchmark's jobs: suites and their starts (``suites``), the episode runner and the policy factory
(``episodes``), what an episode measures (``metrics``), result files (``results``), comparison (``compare``), the
leaderboard (``leaderboard``), baseline tuning (``tune``), training sweeps (``sweep``), the local/Ray backends
(``backends``) and episode videos (``video``).

Imports nothing itself: a module's ``from agents.bench import x`` must not pull in the others (and no import cycle).
"""
