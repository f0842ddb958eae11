"""Tuned gain sets shipped with the package: ``study/tune/gains/<label>.yaml``, each the
``best.yaml`` of a ``quadpayload tune`` of a field-study contestant, with its budget, its
command and its held-out result in its comment (docs/tuning.md, "Shipped gains")."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

GAINS = Path(__file__).with_name("gains")
NOT_OVERRIDES = ("extends", "name", "description")


def shipped() -> dict[str, Path]:
    """The contestant label and file of every shipped gain set."""
    return {p.stem: p for p in sorted(GAINS.glob("*.yaml"))}


def flat(mapping: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """A scenario file's nested mapping as dotted overrides."""
    out: dict[str, Any] = {}
    for key, value in mapping.items():
        if isinstance(value, dict):
            out.update(flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def _gain_set(label: str) -> dict[str, Any]:
    return yaml.safe_load(shipped()[label].read_text())


def tuned_overrides(label: str) -> dict[str, Any]:
    """The overrides of contestant ``label``'s shipped gain set, on its base (``KeyError``:
    none shipped)."""
    return flat({k: v for k, v in _gain_set(label).items() if k not in NOT_OVERRIDES})


def provenance(label: str) -> dict[str, str]:
    """The comment lines of contestant ``label``'s shipped gain set as {what: text}: the
    ``budget``, the command that ``made by`` it, its ``held-out`` result (files.write_best)."""
    out = {}
    for line in shipped()[label].read_text().splitlines():
        if not line.startswith("#"):
            break
        what, _, text = line.lstrip("# ").partition(": ")
        if text:
            out[what] = text
    return out


def tuned_base(label: str) -> str:
    """The scenario contestant ``label``'s shipped gain set extends."""
    return _gain_set(label)["extends"]
