"""The keys a user typed: those of a scenario file's own mapping (or of a mapping given to
``load_scenario``) and of the overrides (``--set``), as opposed to those the scenario inherits
through ``extends``.

Validation drops the keys of another controller kind (:func:`~quadpayload.config.parts.
foreign_keys`), so that a scenario can switch ``controller.kind`` on a base written for another
controller. A typed key is never dropped: :func:`check_given` refuses it, naming the kind that
has it.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel

from quadpayload.config.keys import _model
from quadpayload.config.parts import DEFAULT_CONTROLLER, controller_sections, foreign_keys


def given_keys(mapping: dict, overrides: dict[str, Any]) -> list[str]:
    """The dotted keys typed in ``mapping`` (its ``extends`` aside) and in ``overrides``: every
    key down to a value, an override's mapping value included."""
    keys = _leaves({k: v for k, v in mapping.items() if k != "extends"}, "")
    for key, value in overrides.items():
        keys += _leaves(value, key) if isinstance(value, dict) and value else [key]
    return keys


def _leaves(data: dict, prefix: str) -> list[str]:
    out: list[str] = []
    for key, value in data.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        out += _leaves(value, path) if isinstance(value, dict) and value else [path]
    return out


def check_given(data: dict, given: list[str]) -> None:
    """Refuse (``ValueError``, one line) a typed key that the merged scenario ``data`` would drop:
    a key of another controller kind than the one it selects."""
    controller = data.get("controller")
    dropped = foreign_keys(controller)
    for key in given:
        parts = key.split(".")
        if parts[0] == "controller" and len(parts) > 1 and parts[1] in dropped:
            raise ValueError(_foreign_line(key, controller.get("kind", DEFAULT_CONTROLLER)))


def _foreign_line(key: str, kind: str) -> str:
    """Which other controllers have ``key``, or, where none has all of it, the keys of the
    deepest section of it that one has."""
    parts = key.split(".")[1:]
    reach = {k: _reach(m, parts) for k, m in controller_sections().items() if k != kind}
    owners = [k for k, (depth, _) in reach.items() if depth == len(parts)]
    selected = f"this scenario's controller.kind is {kind}"
    if owners:
        return f"{key} is a key of {', '.join(owners)}; {selected}"
    depth = max(d for d, _ in reach.values())
    model = next(m for d, m in reach.values() if d == depth)
    holders = [k for k, (d, m) in reach.items() if d == depth and m is model]
    where = ".".join(["controller", *parts[:depth]])
    have = ", ".join(f.alias or name for name, f in model.model_fields.items())
    return f"{key}: unknown key; {where} (a key of {', '.join(holders)}) has: {have}; {selected}"


def _reach(model: type[BaseModel], parts: list[str]) -> tuple[int, type[BaseModel]]:
    """How many of ``parts`` are keys of ``model`` and its sections (all of them where one names
    a value: what lies inside a value is the schema's to check), and the last section reached."""
    for depth, part in enumerate(parts):
        info = next((f for name, f in model.model_fields.items() if part in (name, f.alias)),
                    None)
        if info is None:
            return depth, model
        inner = _model(info.annotation)
        if inner is None:
            return len(parts), model
        model = inner
    return len(parts), model
