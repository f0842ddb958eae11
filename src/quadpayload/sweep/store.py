"""The sweep's table and its folder: one Parquet file per chunk of runs (written atomically),
the manifest that ties the folder to one sweep, chunks that do not read back set aside, and the
finished files (``runs.parquet``, ``summary.csv``).

A folder holds::

    sweep.json                  # name, fingerprint, number of runs, chunk size (resume checks it)
    sweep.yaml                  # the validated sweep file
    chunks/chunk-00000.parquet  # one per chunk of consecutive run ids
    runs.parquet, summary.csv   # once every chunk is there
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd
import yaml

from quadpayload.sim.store import atomic_write, atomic_write_text
from quadpayload.sweep.spec import SweepError

if TYPE_CHECKING:
    from quadpayload.sweep.plan import SweepPlan

STATUS_COMPLETED, STATUS_DIVERGED, STATUS_INVALID = "completed", "diverged", "invalid"

METRIC_COLUMNS = (
    "steady_e_m", "rms_e_m",
    "steady_ex_m", "rms_ex_m", "steady_ey_m", "rms_ey_m", "steady_ez_m", "rms_ez_m",
    "peak_u1", "steady_mean_u1", "tv_u1_per_s", "peak_u2", "steady_mean_u2", "tv_u2_per_s",
    "peak_u3", "steady_mean_u3", "tv_u3_per_s", "peak_u4", "steady_mean_u4", "tv_u4_per_s",
    "min_quad_distance_m", "min_quad_payload_distance_m")


def table_columns(plan: SweepPlan) -> list[str]:
    """The columns of the sweep's table, in order: identity, varied values, seed, status,
    headline metrics."""
    return ["run_id", "sample", "controller", "plant", *plan.spec.vary, "seed", "status",
            "message", "t_end_s", *METRIC_COLUMNS]


def cell(value: Any, as_text: bool = False):
    """A varied value as a table cell: a number or a string as it is; with ``as_text`` (a key
    whose values mix kinds, :attr:`SweepPlan.text_keys`) or for anything else, text (JSON for
    lists, mappings, booleans and null)."""
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not as_text and (number or isinstance(value, str)):
        return value
    return value if isinstance(value, str) else json.dumps(value)


def chunk_path(out: Path, index: int) -> Path:
    return out / "chunks" / f"chunk-{index:05d}.parquet"


def _manifest(job, chunk_size: int) -> dict:
    return {"sweep": job.name, "fingerprint": job.fingerprint(), "n_runs": job.n_runs,
            "chunk_size": chunk_size}


def check_manifest(out: Path, job, chunk_size: int) -> None:
    """Write the folder's manifest (``sweep.json``, and the job's description as
    ``sweep.yaml``), or refuse (SweepError) a folder that holds another job or this one in
    chunks of another size. ``job``: a sweep plan or a study plan (``name``, ``n_runs``,
    ``fingerprint()``, ``description()``)."""
    path = out / "sweep.json"
    want = _manifest(job, chunk_size)
    if path.is_file():
        try:
            have = json.loads(path.read_text())
        except (OSError, ValueError):
            have = None
        if have != want:
            if isinstance(have, dict) and have.get("fingerprint") == want["fingerprint"]:
                raise SweepError(f"{out}: holds this {job.kind} in chunks of "
                                 f"{have.get('chunk_size')} runs; resume with --chunk-size "
                                 f"{have.get('chunk_size')} or use a new --out")
            raise SweepError(f"{out}: holds the results of a different {job.kind} (or of this "
                             f"one before it was edited); use a new --out or delete the folder")
    else:
        atomic_write_text(path, json.dumps(want, indent=2) + "\n")
        atomic_write_text(out / "sweep.yaml", yaml.safe_dump(job.description(), sort_keys=False))


def write_chunk(out: Path, index: int, df: pd.DataFrame) -> None:
    atomic_write(chunk_path(out, index), lambda p: df.to_parquet(p, index=False))


def set_aside_corrupt(out: Path, chunks: list[list[int]]) -> list[int]:
    """Rename every chunk file that does not read back as its runs (``*.corrupt``), so that
    its runs run again; returns their indices and says so on stderr."""
    bad = []
    for i, runs in enumerate(chunks):
        path = chunk_path(out, i)
        if not path.is_file():
            continue
        try:
            ids = pd.read_parquet(path, columns=["run_id"])["run_id"].tolist()
            ok = ids == runs
        except Exception:   # truncated or not parquet: whatever pyarrow raises
            ok = False
        if not ok:
            path.replace(path.with_name(path.name + ".corrupt"))
            bad.append(i)
            print(f"quadpayload: sweep chunk {path.name} does not read back; set aside as "
                  f"{path.name}.corrupt, its {len(runs)} runs run again", file=sys.stderr)
    return bad


def read_table(out: Path, columns: list[str], n_chunks: int) -> pd.DataFrame:
    """The rows of the chunks on disk, sorted by run id (an empty table of ``columns`` when
    there are none)."""
    parts = [pd.read_parquet(chunk_path(out, i)) for i in range(n_chunks)
             if chunk_path(out, i).is_file()]
    if not parts:
        return pd.DataFrame(columns=columns)
    df = pd.concat(parts, ignore_index=True)
    return df.sort_values("run_id", kind="stable").reset_index(drop=True)


def write_finished(out: Path, table: pd.DataFrame, summary: pd.DataFrame) -> dict[str, Path]:
    """``runs.parquet`` and ``summary.csv`` of a complete sweep (each written atomically)."""
    return {"runs": atomic_write(out / "runs.parquet",
                                 lambda p: table.to_parquet(p, index=False)),
            "summary": atomic_write_text(out / "summary.csv", summary.to_csv(index=False))}
