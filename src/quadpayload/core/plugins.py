"""Parts from installed packages: each entry point of the group ``quadpayload.parts`` names a
module that registers parts when imported (``stages.register``). The package loads them right
after its own parts, in every process that looks a part up: the command line, a sweep, a study,
a Dask worker. A package declares one in its ``pyproject.toml``::

    [project.entry-points."quadpayload.parts"]
    pd_hover = "pd_hover"

Their parts are importable by module name in any process, so they compile into the on-disk
cache like the package's own, and the cache's stamp covers their sources
(:mod:`quadpayload.core.compile_cache`).
"""

from __future__ import annotations

import functools
import importlib.util
from importlib.metadata import EntryPoint, entry_points
from pathlib import Path

GROUP = "quadpayload.parts"


class PluginError(ImportError):
    """An installed part plugin failed to load (bad input from the environment: exit 2)."""


@functools.cache
def plugin_entry_points() -> tuple[EntryPoint, ...]:
    """The entry points of :data:`GROUP`, sorted by name (one load order on every machine);
    read once per process (a scan of every installed distribution), as the sources a process
    compiles from are those it found at start."""
    return tuple(sorted(entry_points(group=GROUP), key=lambda ep: ep.name))


def plugin_modules() -> tuple[str, ...]:
    """The modules the plugins name."""
    return tuple(ep.module for ep in plugin_entry_points())


def load_plugins() -> None:
    """Import every plugin's module (its parts register themselves)."""
    for ep in plugin_entry_points():
        try:
            ep.load()
        except Exception as exc:
            raise PluginError(f"the part plugin {ep.name!r} (entry point {ep.value!r} of "
                              f"{GROUP}) failed to load: {type(exc).__name__}: {exc}") from exc


def from_plugin(module: str) -> bool:
    """True if ``module`` is a plugin's module or inside its package."""
    return any(module == name or module.startswith(f"{name}.") for name in plugin_modules())


def plugin_source_files() -> list[Path]:
    """The Python files of the plugins: each module's package directory, or the module's own
    file for a top-level module; found without importing the modules."""
    files: set[Path] = set()
    for name in plugin_modules():
        top = name.split(".")[0]
        try:
            spec = importlib.util.find_spec(top)
        except (ImportError, ValueError):
            continue
        if spec is None or spec.origin is None:
            continue
        origin = Path(spec.origin)
        if spec.submodule_search_locations:  # a package: every file in it
            files.update(p for loc in spec.submodule_search_locations
                         for p in Path(loc).rglob("*.py"))
        elif origin.suffix == ".py":
            files.add(origin)
    return sorted(files)
