"""The keys a user typed: those of a scenario file's own mapping (or of a mapping given to
``load_scenario``) and of the overrides (``--set``), as opposed to those the scenario inherits
through ``extends``.

Validation drops the keys of another part's section (:func:`~quadpayload.config.parts.
foreign_keys`: another controller kind's, another plant's, sensors', actuators' or
environment's), so that a scenario can switch ``controller.kind`` or ``actuators.model`` on a
base written for another part. A typed key is never dropped: :func:`check_given` refuses it,
naming the part that has it.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel

from quadpayload.config.keys import _model
from quadpayload.config.parts import STAGE_BASES, foreign_keys, kind_key, sections_of, selected_kind

# the sections whose parts have keys of their own
CHOICE_SECTIONS = ("controller", *STAGE_BASES)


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
    a key of another part's section than the one it selects."""
    for stage in CHOICE_SECTIONS:
        value = data.get(stage)
        dropped = foreign_keys(value, stage)
        for key in given:
            parts = key.split(".")
            if parts[0] == stage and len(parts) > 1 and parts[1] in dropped:
                raise ValueError(_foreign_line(key, stage, selected_kind(stage, value)))


def _foreign_line(key: str, stage: str, kind: str) -> str:
    """Which other parts of ``stage`` have ``key``, or, where none has all of it, the keys of the
    deepest section of it that one has."""
    parts = key.split(".")[1:]
    reach = {k: _reach(m, parts) for k, m in sections_of(stage).items() if k != kind}
    owners = [k for k, (depth, _) in reach.items() if depth == len(parts)]
    selected = f"this scenario's {kind_key(stage)} is {kind}"
    if owners:
        return f"{key} is a key of {', '.join(owners)}; {selected}"
    depth = max(d for d, _ in reach.values())
    model = next(m for d, m in reach.values() if d == depth)
    holders = [k for k, (d, m) in reach.items() if d == depth and m is model]
    where = ".".join([stage, *parts[:depth]])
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
