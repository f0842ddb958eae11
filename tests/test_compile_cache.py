"""The kernels' on-disk cache is keyed on every kernel source (core/compile_cache.py)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import quadpayload
from quadpayload.core import compile_cache

PACKAGE = Path(quadpayload.__file__).resolve().parent

# divergence_margin (sim/engine.py) reads the attitude limit of core/layout.py as a constant of
# its compiled code: at a zero state its margin is that limit (the smallest of the limits)
PROBE = ("import numpy as np; from quadpayload.sim.engine import divergence_margin; "
         "print(divergence_margin(np.zeros(36), 3, False)[0])")


def _margin(tree: Path, cache: Path) -> float:
    env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_CACHE_DIR=str(cache))
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, check=True,
                         capture_output=True, text=True).stdout
    return float(out.split()[-1])


def test_an_edit_to_a_module_the_kernel_reads_recompiles_it(tmp_path):
    """Edit core/layout.py in a copy of the package: engine.py's cached divergence_margin
    sees the new limit (numba's own stamp, engine.py's time and size, would keep the old)."""
    tree = tmp_path / "src"
    shutil.copytree(PACKAGE, tree / "quadpayload",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    cache = tmp_path / "cache"
    assert _margin(tree, cache) == 1.5
    assert _margin(tree, cache) == 1.5  # from the cache
    layout = tree / "quadpayload" / "core" / "layout.py"
    text = layout.read_text()
    assert "ATTITUDE_LIMIT = 1.5\n" in text
    layout.write_text(text.replace("ATTITUDE_LIMIT = 1.5\n", "ATTITUDE_LIMIT = 1.25\n"))
    assert _margin(tree, cache) == 1.25


def test_every_compiled_source_is_hashed():
    """A module with a kernel or an overload outside the hashed sources would go stale."""
    hashed = set(compile_cache.kernel_source_files())
    compiled = re.compile(r"@kernel\(|@overload\(|njit\(")
    outside = [p.relative_to(PACKAGE).as_posix() for p in PACKAGE.rglob("*.py")
               if p not in hashed and compiled.search(p.read_text())]
    assert outside == []


def test_the_hash_changes_with_any_kernel_source_and_only_with_one(tmp_path):
    copy = tmp_path / "quadpayload"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    original = compile_cache.source_hash(copy)
    assert re.fullmatch(r"[0-9a-f]{64}", original)
    assert original == compile_cache.source_hash(PACKAGE)
    (copy / "cli" / "run.py").write_text("# not a kernel source\n")
    compile_cache.source_hash.cache_clear()
    assert compile_cache.source_hash(copy) == original
    (copy / "core" / "plants" / "cable.py").write_bytes(
        (PACKAGE / "core" / "plants" / "cable.py").read_bytes() + b"\n")
    compile_cache.source_hash.cache_clear()
    assert compile_cache.source_hash(copy) != original
