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

from quadpayload.sim.lock import LOCK, folder_lock
from quadpayload.sim.metrics import paused_gc


def package_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("quadpayload")
    except PackageNotFoundError:  # running from a source tree
        return "0+unknown"


def atomic_write(path: str | Path, writer) -> Path:
    """Call ``writer(tmp_path)`` on a temporary file beside ``path``, then rename it over
    ``path``: a killed run never leaves a half-written file, and a failed write (a full disk)
    removes its temporary file and raises an ``OSError`` that names ``path``."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise _naming(exc, path) from None
    os.close(fd)
    try:
        writer(Path(tmp))
        # mkstemp creates the file 0600; give the result the permissions of a normal file
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise _naming(exc, path) from None
        raise
    return path


def _naming(exc: OSError, path: Path) -> OSError:
    """``exc`` as a plain OSError about ``path`` (pyarrow's, say, names no file)."""
    if not exc.errno:
        return exc
    return OSError(exc.errno, os.strerror(exc.errno), str(path))


def atomic_write_text(path: str | Path, text: str) -> Path:
    return atomic_write(path, lambda p: p.write_text(text))


MANIFEST = "manifest.json"


class ResultError(ValueError):
    """A path that is not a complete result (temporary, interrupted, foreign or mixed)."""


def _sha256(path: Path) -> str:
    import hashlib

    h = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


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
    writer of the same folder is refused (:class:`~quadpayload.sim.lock.FolderBusy`) while the
    first holds its lock.
    """
    import uuid

    out_dir.mkdir(parents=True, exist_ok=True)
    with folder_lock(out_dir):
        (out_dir / MANIFEST).unlink(missing_ok=True)
        for stale in out_dir.glob(".*.tmp"):   # left by a killed writer
            stale.unlink(missing_ok=True)
        nc = atomic_write(out_dir / "result.nc", write_nc)
        mj = atomic_write_text(out_dir / "metrics.json", metrics_text)
        manifest = {"run_id": uuid.uuid4().hex,
                    "files": {p.name: _sha256(p) for p in (nc, mj)}}
        atomic_write_text(out_dir / MANIFEST, json.dumps(manifest, indent=2) + "\n")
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

    try:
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
    except (RuntimeError, OSError):
        _raise_if_the_file_cannot_grow(path)
        raise


def _raise_if_the_file_cannot_grow(path: Path) -> None:
    """netCDF-C reports a failed write as "HDF error" (a RuntimeError), and a file it could not
    start as "Permission denied": when the file cannot grow by a block (a full disk, a quota, a
    file size limit), raise that OSError instead, so that the disk is named, not a bug."""
    try:
        with open(path, "ab") as fh:
            fh.write(bytes(1 << 16))
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        raise OSError(exc.errno, os.strerror(exc.errno), str(path)) from None


# lossless: zlib's fastest level on byte-shuffled values (the bytes of neighbouring samples of
# a float line up, so they compress), in chunks of whole rows of up to this many samples
COMPRESSION_LEVEL = 1
CHUNK_SAMPLES = 4096


def _compression(values: np.ndarray) -> dict:
    """The netCDF4 storage options of a numeric variable: compressed and chunked along its
    first dimension (time, for the logs), or none for a scalar or an empty one."""
    if values.ndim == 0 or values.size == 0:
        return {}
    chunks = (min(values.shape[0], CHUNK_SAMPLES), *values.shape[1:])
    return {"zlib": True, "complevel": COMPRESSION_LEVEL, "shuffle": True, "chunksizes": chunks}


def _variable(nc, name: str, dims: tuple, values: np.ndarray, attrs: dict) -> None:
    if values.dtype.kind in "US":
        var = nc.createVariable(name, str, dims)
        for i, v in enumerate(values):
            var[i] = str(v)
    else:
        fill = {"fill_value": np.nan} if values.dtype.kind == "f" else {}
        var = nc.createVariable(name, values.dtype, dims, **fill, **_compression(values))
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
