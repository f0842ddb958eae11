"""The paper's section-4 study (``quadpayload reproduce``): its runs (:mod:`.study`), the
claims as data (:mod:`.claims`, :mod:`.beyond`), the errata, the summary and the report."""
