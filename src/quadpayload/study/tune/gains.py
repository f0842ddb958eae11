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


def tuned_overrides(label: str) -> dict[str, Any]:
    """The overrides of contestant ``label``'s shipped gain set, on its base (``KeyError``:
    none shipped)."""
    data = yaml.safe_load(shipped()[label].read_text())
    return flat({k: v for k, v in data.items() if k not in NOT_OVERRIDES})
