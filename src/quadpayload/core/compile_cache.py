"""numba's on-disk cache for the package's kernels, keyed on the source of every kernel.

numba stamps a cached function with its own file's modification time and size. A kernel's
compiled code also holds every function it calls or inlines and every module-level constant it
reads (``layout.py``'s indices, another part's kernel), so an edit in one of those files would
leave the caller's cached code stale. Here the stamp of every kernel is a hash of the bytes of
all the kernel sources (:data:`KERNEL_SOURCES`) beside numba's own stamp: an edit to any of
them recompiles whatever is cached. The cache lives where numba would put it
(``NUMBA_CACHE_DIR`` if set, else the ``__pycache__`` beside the source, else the user-wide
cache directory).
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from numba.core import caching

from quadpayload.core.plugins import from_plugin, plugin_source_files

_PACKAGE = Path(__file__).resolve().parent.parent

# the files whose source a compiled kernel may hold: every module of core/, the engine and the
# environments' kernels (actions, observations, rewards, the step's end)
KERNEL_SOURCES = ("core", "sim/engine.py", "envs/actions.py", "envs/observations.py",
                  "envs/rewards.py", "envs/step.py")


def kernel_source_files(package: Path = _PACKAGE) -> list[Path]:
    """The kernel sources of the package at ``package``, sorted (what :func:`source_hash`
    reads)."""
    files = []
    for entry in KERNEL_SOURCES:
        path = package / entry
        files.extend(sorted(path.rglob("*.py")) if path.is_dir() else [path])
    return files


@functools.cache
def source_hash(package: Path = _PACKAGE) -> str:
    """SHA-256 of the kernel sources' relative paths and bytes, and of the installed part
    plugins' sources (an integrator holds their kernels too): the stamp of every cached kernel
    of this process (computed once: the sources a process compiled from are the ones it
    imported)."""
    digest = hashlib.sha256()
    sources = [(p, p.relative_to(package).as_posix()) for p in kernel_source_files(package)]
    sources += [(p, p.name) for p in plugin_source_files()]
    for path, name in sources:
        digest.update(name.encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def _stamped(locator: type) -> type:
    """``locator`` with the kernel sources' hash as its source stamp."""

    class Stamped(locator):
        def get_source_stamp(self):
            # numba's own stamp too: a kernel outside the package is stamped by its own file
            return source_hash(), super().get_source_stamp()

    Stamped.__name__ = Stamped.__qualname__ = f"SourceHashed{locator.__name__}"
    return Stamped


class _KernelCacheImpl(caching.CompileResultCacheImpl):
    _locator_classes = [_stamped(c) for c in caching.CompileResultCacheImpl._locator_classes]


def portable_module(module: str) -> bool:
    """True for a module that any process can import by name: the package's or an installed
    plugin's (not a test's or a script's)."""
    return module.startswith("quadpayload.") or from_plugin(module)


def portable(numba_type) -> bool:
    """True if every named tuple in ``numba_type`` is of a class of a :func:`portable_module`."""
    cls = getattr(numba_type, "instance_class", None)
    if cls is not None and not portable_module(cls.__module__):
        return False
    inner = getattr(numba_type, "types", ())
    if hasattr(numba_type, "item_type"):   # a typed List of them (sim.engine.step_worlds)
        inner = (numba_type.item_type,)
    return all(portable(t) for t in inner)


class KernelCache(caching.FunctionCache):
    """numba's function cache with the kernel sources' hash as the stamp of every entry."""

    _impl_class = _KernelCacheImpl

    def save_overload(self, sig, data):
        # the index pickles a signature's types by module name, and a process that cannot
        # import one fails to read the whole index: a package kernel, whose index every
        # process reads, called with a bundle from outside (a trajectory defined in a test)
        # is compiled for this process only
        if (portable_module(self._py_func.__module__)
                and not all(portable(t) for t in getattr(sig, "args", sig))):
            return
        super().save_overload(sig, data)


def enable(dispatcher):
    """Give ``dispatcher`` (a ``numba.njit`` dispatcher created with ``cache=False``) the
    on-disk cache keyed on the kernel sources; returns it. Under ``NUMBA_DISABLE_JIT=1`` njit
    hands back the Python function itself, which is returned as it is."""
    if hasattr(dispatcher, "py_func"):
        dispatcher._cache = KernelCache(dispatcher.py_func)
    return dispatcher
