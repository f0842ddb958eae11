"""The files of one run as one unit: ``result.nc`` (NetCDF4), ``metrics.json`` and a
``manifest.json`` with their checksums, written last; a folder is whole or refused on reading.

Every file is written to a temporary name and renamed, so a killed run leaves no half file.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from quadpayload.sim.metrics import paused_gc


def package_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("quadpayload")
    except PackageNotFoundError:  # running from a source tree
        return "0+unknown"


def atomic_write(path: str | Path, writer) -> Path:
    """Call ``writer(tmp_path)`` on a temporary file beside ``path``, then rename it over
    ``path``: a killed run never leaves a half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        writer(Path(tmp))
        # mkstemp creates the file 0600; give the result the permissions of a normal file
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    return atomic_write(path, lambda p: p.write_text(text))


MANIFEST = "manifest.json"
LOCK = ".quadpayload.lock"


class ResultError(ValueError):
    """A path that is not a complete result (temporary, interrupted, foreign or mixed)."""


def _sha256(path: Path) -> str:
    import hashlib

    h = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _lock(out_dir: Path) -> Path:
    """Take ``out_dir``'s writer lock (a file holding our pid); refuse while another live
    process holds it."""
    lock = out_dir / LOCK
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            owner = _lock_owner(lock)
            if owner is None:
                lock.unlink(missing_ok=True)   # left by a process that is gone
                continue
            raise ResultError(f"{out_dir}: another run (pid {owner}) is writing this "
                              f"folder") from None
        with os.fdopen(fd, "w") as fh:
            fh.write(str(os.getpid()))
        return lock
    raise ResultError(f"{out_dir}: cannot take the folder's lock {lock}")


def _lock_owner(lock: Path) -> int | None:
    """The pid in a lock file if that process is alive, else None."""
    try:
        pid = int(lock.read_text().strip() or 0)
        os.kill(pid, 0)
    except (ValueError, ProcessLookupError, FileNotFoundError):
        return None
    except PermissionError:   # alive, another user's
        pass
    return pid


def metrics_text(metrics: dict) -> str:
    """The text of ``metrics.json``: the mapping indented by two spaces, each entry of its
    ``quads`` on one line. One line per quad lets the C encoder write each (the indenting
    encoder is pure Python, several times slower, and 10^5 quads are millions of numbers),
    and keeps the file readable by eye."""
    quads = metrics.get("quads")
    head = json.dumps({**metrics, "quads": []}, indent=2) + "\n"
    if not quads:
        return head
    encode = json.JSONEncoder().encode
    with paused_gc():
        rows = ",\n    ".join(map(encode, quads))
    # the top-level key's empty list: a line break in a string value would be escaped, so
    # only the structure can spell it
    return head.replace('\n  "quads": []', f'\n  "quads": [\n    {rows}\n  ]', 1)


def write_run_folder(out_dir: Path, write_nc, metrics_text: str) -> tuple[Path, Path]:
    """Write a run's ``result.nc`` (by ``write_nc(path)``) and ``metrics.json`` into
    ``out_dir`` as one unit.

    The old manifest goes first, each file is written to a temporary name and renamed, and the
    manifest (the run's id and the files' SHA-256) comes last. An interrupted or killed write
    leaves a folder without a matching manifest, which :func:`load_result` refuses; a second
    writer of the same folder is refused while the first holds the lock.
    """
    import uuid

    out_dir.mkdir(parents=True, exist_ok=True)
    lock = _lock(out_dir)
    try:
        (out_dir / MANIFEST).unlink(missing_ok=True)
        for stale in out_dir.glob(".*.tmp"):   # left by a killed writer
            stale.unlink(missing_ok=True)
        nc = atomic_write(out_dir / "result.nc", write_nc)
        mj = atomic_write_text(out_dir / "metrics.json", metrics_text)
        manifest = {"run_id": uuid.uuid4().hex,
                    "files": {p.name: _sha256(p) for p in (nc, mj)}}
        atomic_write_text(out_dir / MANIFEST, json.dumps(manifest, indent=2) + "\n")
    finally:
        lock.unlink(missing_ok=True)
    return nc, mj


def check_run_folder(folder: Path) -> None:
    """Raise :class:`ResultError` unless ``folder`` holds a whole run: a manifest that matches
    its files. A folder with neither manifest nor metrics.json (a result.nc copied on its own)
    is not a run folder and passes."""
    manifest = folder / MANIFEST
    if not manifest.is_file():
        if not ((folder / "metrics.json").exists() or (folder / LOCK).exists()
                or any(folder.glob(".*.tmp"))):
            return
        raise ResultError(f"{folder}: an incomplete result folder (no {MANIFEST}: its run was "
                          f"interrupted while writing, or is still writing)")
    try:
        files = json.loads(manifest.read_text())["files"]
    except (ValueError, KeyError, TypeError):
        raise ResultError(f"{manifest}: not a quadpayload manifest") from None
    for name, digest in files.items():
        path = folder / name
        if not path.is_file() or _sha256(path) != digest:
            raise ResultError(f"{path}: does not match {MANIFEST} (written by another run, or "
                              f"changed since)")


def write_netcdf(path: Path, data: dict, coords: dict, attrs: dict) -> None:
    """A run's variables, coordinates and metadata (see
    :func:`quadpayload.sim.results.dataset_content`) as a NetCDF4 file that
    ``xarray.open_dataset`` reads back as :func:`~quadpayload.sim.results.to_dataset` gives it."""
    import netCDF4

    with netCDF4.Dataset(path, "w", format="NETCDF4") as nc:
        for name, c in coords.items():
            dims, values, var_attrs = c if isinstance(c, tuple) else ((name,), c, {})
            dims = (dims,) if isinstance(dims, str) else dims
            values = np.asarray(values)
            nc.createDimension(name, values.shape[0])
            _variable(nc, name, dims, values, var_attrs)
        for name, (dims, values, var_attrs) in data.items():
            _variable(nc, name, dims, np.asarray(values), var_attrs)
        nc.setncatts(dict(attrs))


def _variable(nc, name: str, dims: tuple, values: np.ndarray, attrs: dict) -> None:
    if values.dtype.kind in "US":
        var = nc.createVariable(name, str, dims)
        for i, v in enumerate(values):
            var[i] = str(v)
    else:
        fill = {"fill_value": np.nan} if values.dtype.kind == "f" else {}
        var = nc.createVariable(name, values.dtype, dims, **fill)
        var[...] = values
    if attrs:
        var.setncatts(attrs)


def load_result(path: str | Path):
    """Open a ``result.nc`` written by :meth:`Result.save` (loaded into memory), or the run
    folder holding it. Refuses (:class:`ResultError`) a temporary file and a folder whose
    manifest is missing or does not match its files."""
    import xarray as xr

    path = Path(path)
    if path.is_dir():
        path = path / "result.nc"
    if path.name.startswith(".") and path.name.endswith(".tmp"):
        raise ResultError(f"{path}: a temporary file of an interrupted write, not a result")
    if not path.is_file():
        raise ResultError(f"{path}: no such file")
    with xr.open_dataset(path, engine="netcdf4") as opened:
        ds = opened.load()
    if "scenario" not in ds.attrs or "position" not in ds:
        raise ResultError(f"{path}: not a quadpayload result (no scenario and position)")
    check_run_folder(path.parent)
    return ds
