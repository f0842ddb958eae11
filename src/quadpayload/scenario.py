"""Scenario files: loading, ``extends``, dotted overrides, validation, the shipped registry.

A scenario is a YAML mapping of the sections of :class:`quadpayload.config.Scenario`. A file may
start from another with ``extends: <shipped id or path>``; its own keys are merged over it.
"""

from __future__ import annotations

import copy
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from .config import Scenario


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the field and what is allowed."""


def shipped_ids() -> list[str]:
    """Ids of the scenarios that ship with the package."""
    root = resources.files("quadpayload") / "scenarios"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def _read_yaml(text: str, origin: str) -> dict[str, Any]:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError(f"{origin}: YAML syntax error{where}: {problem}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ScenarioError(f"{origin}: a scenario must be a mapping of sections, "
                            f"got {type(data).__name__}")
    return data


def _raw(source: str | Path, seen: tuple[str, ...] = ()) -> dict[str, Any]:
    """The merged mapping of a shipped id or a YAML path, ``extends`` resolved."""
    source = str(source)
    if source in shipped_ids():
        text = (resources.files("quadpayload") / "scenarios" / f"{source}.yaml").read_text()
        origin = f"scenario '{source}'"
    else:
        path = Path(source)
        if not path.is_file():
            raise ScenarioError(f"scenario '{source}': no such file, and not a shipped id "
                                f"(shipped: {', '.join(shipped_ids())})")
        text = path.read_text()
        origin = str(path)
    if source in seen:
        raise ScenarioError(f"{origin}: 'extends' forms a cycle: {' -> '.join(seen + (source,))}")
    data = _read_yaml(text, origin)
    base = data.pop("extends", None)
    if base is None:
        return data
    return deep_merge(_raw(base, seen + (source,)), data)


def deep_merge(base: dict, over: dict) -> dict:
    """``over`` merged into a copy of ``base``; mappings merge, everything else replaces."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def set_dotted(data: dict, key: str, value: Any) -> None:
    """Set ``data['a']['b'] = value`` for ``key = 'a.b'``, creating mappings on the way."""
    parts = key.split(".")
    if not all(parts):
        raise ScenarioError(f"--set {key}: empty part in the dotted key")
    node = data
    for part in parts[:-1]:
        nxt = node.get(part)
        if nxt is None:
            nxt = node[part] = {}
        if not isinstance(nxt, dict):
            raise ScenarioError(f"--set {key}: '{part}' is a value, not a section")
        node = nxt
    node[parts[-1]] = value


def parse_overrides(pairs: list[str] | None) -> dict[str, Any]:
    """``["a.b=1", "c=[1, 2]"]`` -> ``{"a.b": 1, "c": [1, 2]}``; values are parsed as YAML."""
    out: dict[str, Any] = {}
    for pair in pairs or []:
        if "=" not in pair:
            raise ScenarioError(f"--set {pair}: expected KEY=VALUE")
        key, text = pair.split("=", 1)
        out[key.strip()] = _read_yaml(f"v: {text}", f"--set {key}")["v"] if text.strip() else None
    return out


def format_validation_error(exc: ValidationError, origin: str) -> str:
    lines = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"])
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = "unknown key (not a field of this section)"
        given = err.get("input")
        shown = "" if err["type"] in ("extra_forbidden", "missing") or isinstance(given, dict) \
            else f" (got {given!r})"
        lines.append(f"{loc}: {msg}{shown}" if loc else f"{msg}{shown}")
    return f"{origin}: invalid scenario\n  " + "\n  ".join(lines)


def validate(data: dict[str, Any], origin: str = "scenario") -> Scenario:
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(format_validation_error(exc, origin)) from None


def load_scenario(source: str | Path | dict, overrides: dict[str, Any] | None = None) -> Scenario:
    """Load, merge and validate a scenario.

    Parameters
    ----------
    source : shipped id (``quadpayload scenarios``), path to a YAML file, or a mapping.
    overrides : dotted keys to values, e.g. ``{"controller.kind": "nsmc", "sim.t_final": 10}``.
    """
    if isinstance(source, dict):
        data, origin = copy.deepcopy(source), "scenario"
        base = data.pop("extends", None)
        if base is not None:
            data = deep_merge(_raw(base), data)
    else:
        data, origin = _raw(source), f"scenario '{source}'"
        data.setdefault("name", Path(str(source)).stem)
    for key, value in (overrides or {}).items():
        set_dotted(data, key, value)
    return validate(data, origin)


def scenario_yaml(scenario: Scenario) -> str:
    """The fully resolved scenario as YAML (what ``quadpayload show`` prints)."""
    data = scenario.model_dump(mode="json", by_alias=True)
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None)
