"""The Monte Carlo field study (``quadpayload study field``): its plan (:mod:`.plan`), the runs
(:mod:`.study`), the outcome measures, the leaderboard with its intervals, and the report."""
