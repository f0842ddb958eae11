"""The studies: the paper's section-4 study (``quadpayload reproduce``: its claims as data, the
report that judges them) and the field study (``quadpayload study field``: its leaderboard and
report). Imports ``config``, ``core``, ``sim``, ``viz`` and ``sweep`` (the chunked runs)."""
