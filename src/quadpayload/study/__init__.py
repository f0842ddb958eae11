"""The studies: the paper's section-4 study (the runs of ``quadpayload reproduce``, the paper's
claims as data, the report that gives each claim its verdict) and the field study (``quadpayload
study field``: every controller under every condition axis, its leaderboard and report). Both
reports are Markdown and self-contained HTML. Imports ``config``, ``core``, ``sim``, ``viz``
and ``sweep`` (the field study runs on its chunked execution)."""
