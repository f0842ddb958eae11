"""The sizes of the field study (``--size``): repetitions per cell and run length. Plain data,
so that the command line names them without importing the study."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Size:
    """How big a study is: repetitions per cell and the run length [s]."""

    repetitions: int
    t_final: float


# small: 21 cells x 9 controllers x 10 = 1890 runs of 60 s per gain set (minutes on 2 cores;
# twice that with the tuned gains beside the hand-set, plan.with_gains); standard:
# 5670 runs of 120 s; full: 18 900 runs of 120 s (a Dask cluster); docs/field-study.md
SIZES = {
    "small": Size(repetitions=10, t_final=60.0),
    "standard": Size(repetitions=30, t_final=120.0),
    "full": Size(repetitions=100, t_final=120.0),
}
