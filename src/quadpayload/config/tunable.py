"""Search spaces: the keys of a controller's section worth tuning, declared beside the section.

A controller's section class lists them in its ``tunable`` class attribute, a tuple of
:class:`Tunable` (a plug-in's controller does the same in its own module)::

    class MyConfig(ControllerSection):
        kind: Literal["mine"] = "mine"
        gain: PositiveFloat = quantity(2.0, "1/s", "the loop's gain")
        tunable: ClassVar[tuple[Tunable, ...]] = (Tunable("gain", 0.5, 8.0, log=True),)

``quadpayload keys --tunable`` lists them and ``quadpayload tune`` samples them
(docs/tuning.md). A key is dotted below ``controller.`` (``tilt.filter_rate``); ``when`` names
the configuration under which the key matters (``{"tracking": ("tilt",)}``), judged on the
configuration being tuned, so a key of an option that is off is not sampled.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

TYPES = ("float", "int", "choice")


@dataclass(frozen=True)
class Tunable:
    """One key of a search space: a float or int range (``log``: sampled on a log scale), or
    ``choices``; ``when`` maps keys of the same section to the values under which this key
    matters; ``unset`` is the value the controller uses where the key's default is null (e.g.
    the gain profile's eta), so that the default can be a trial of its own."""

    key: str
    low: float | None = None
    high: float | None = None
    log: bool = False
    type: str = "float"
    choices: tuple = ()
    when: dict[str, tuple] = field(default_factory=dict)
    unset: Any = None

    def __post_init__(self) -> None:
        if self.type not in TYPES:
            raise ValueError(f"tunable {self.key!r}: type {self.type!r}; allowed: {TYPES}")
        if self.type == "choice":
            if len(self.choices) < 2:
                raise ValueError(f"tunable {self.key!r}: a choice needs two or more choices")
            return
        if self.low is None or self.high is None or not self.low < self.high:
            raise ValueError(f"tunable {self.key!r}: needs low < high, got {self.low}, "
                             f"{self.high}")
        if self.log and not self.low > 0.0:
            raise ValueError(f"tunable {self.key!r}: a log scale needs low > 0, got {self.low}")

    @property
    def scale(self) -> str:
        return "log" if self.log else "linear"

    def range_text(self) -> str:
        if self.type == "choice":
            return ", ".join(map(str, self.choices))
        return f"[{self.low:g}, {self.high:g}]"

    def contains(self, value: Any) -> bool:
        if self.type == "choice":
            return value in self.choices
        return isinstance(value, (int, float)) and self.low <= value <= self.high

    def applies(self, section) -> bool:
        """Whether this key matters for ``section`` (a validated controller section)."""
        return all(lookup(section, key) in values for key, values in self.when.items())

    def current(self, section) -> Any:
        """The value ``section`` uses for this key (``unset`` where the key is null)."""
        value = lookup(section, self.key)
        return self.unset if value is None else value


def lookup(section, key: str) -> Any:
    """The value of dotted ``key`` in a section (its alias or its field name)."""
    value = section
    for part in key.split("."):
        name = _field_name(type(value), part)
        value = getattr(value, name)
    return value


def _field_name(model: type, key: str) -> str:
    for name, info in model.model_fields.items():
        if key in (name, info.alias):
            return name
    raise KeyError(key)


def search_space(section: type) -> tuple[Tunable, ...]:
    """The tunable keys a controller's section class declares (none: ``()``)."""
    return tuple(getattr(section, "tunable", ()))


def check_space(kind: str, section: type) -> None:
    """Refuse (``ValueError``, naming the key) a declared space whose key is not a key of the
    section, whose ``when`` names an unknown key, or whose default lies outside its range."""
    defaults = section.model_validate({"kind": kind}) if "kind" in section.model_fields else None
    seen = set()
    for t in search_space(section):
        where = f"controller.kind {kind!r}: tunable {t.key!r}"
        if t.key in seen:
            raise ValueError(f"{where} is declared twice")
        seen.add(t.key)
        for key in (t.key, *t.when):
            try:
                _resolve_field(section, key)
            except KeyError:
                raise ValueError(f"{where}: {key!r} is not a key of the section") from None
        if defaults is not None and t.applies(defaults):
            value = t.current(defaults)
            if value is not None and not t.contains(value):
                raise ValueError(f"{where}: the default {value!r} lies outside "
                                 f"{t.range_text()}")


def _resolve_field(section: type, key: str) -> None:
    """``KeyError`` unless dotted ``key`` names a field of ``section`` (nested sections
    included)."""
    model: Any = section
    for part in key.split("."):
        if not hasattr(model, "model_fields"):
            raise KeyError(key)
        model = model.model_fields[_field_name(model, part)].annotation
