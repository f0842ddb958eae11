"""Every scenario key as data: one record per dotted key (as ``--set`` takes it) with its type,
default, allowed range, unit and description, read from the schema and from the sections that
the controller parts and the trajectories register.

The ranges come from the fields' constraints (``gt``, ``ge``, ``lt``, ``le``, on the field or in
its type, e.g. ``PositiveFloat``, ``Angle``), the choices from ``Literal`` types and from the
registry of kinds, the units from :func:`~quadpayload.config.schema.quantity`. A section with
kinds (``controller``, ``leader``) gives its ``kind`` key, then each kind's own keys; a stage's
section (``plant``, ``sensors``, ``actuators``, ``environment``) its keys, then those of each
part's own section (``actuators.time_constant``: ``rotors``).
``quadpayload keys`` prints the records; docs/keys.md is generated from them.
"""

from __future__ import annotations

import types
from dataclasses import dataclass
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import annotated_types
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from quadpayload.config.leader import LeaderSection, leader_sections
from quadpayload.config.parts import (
    STAGE_BASES,
    ControllerSection,
    controller_sections,
    registered_kinds,
    stage_sections,
)
from quadpayload.config.schema import Scenario

# the section of the scenario's own top-level keys (name, description)
TOP_SECTION = "scenario"

_BOUND_TYPES = ((annotated_types.Gt, ">", "gt"), (annotated_types.Ge, ">=", "ge"),
                (annotated_types.Lt, "<", "lt"), (annotated_types.Le, "<=", "le"))


@dataclass(frozen=True)
class KeyRecord:
    """One scenario key.

    key : the dotted key, e.g. ``controller.eta``; ``[]`` marks the items of a list
        (``leader.points[].t``).
    section : its top-level section (``sim``, ``controller``, ...; :data:`TOP_SECTION` for
        ``name`` and ``description``).
    kind : the ``kind`` of the section for which the key exists (``nsmc`` for
        ``controller.k_n``, ``circle`` for ``leader.radius``); None where it always does.
    type : the value's form in words (``number``, ``list of 3 numbers``, ``number or null``).
    default : the default as a YAML/JSON value (None is ``null``); None with ``required``.
    required : the key has no default.
    bounds : the constraints on every number of the value, as (operator, bound) pairs with the
        operators ``>``, ``>=``, ``<``, ``<=``, lower bounds first.
    choices : the allowed values of a choice (a ``Literal`` or a registered kind), else empty.
    unit : SI unit (``1``: dimensionless; ``mixed``: per component, see the description), or
        None where the value is no physical quantity (a choice, a count, a name).
    description : what the key means.
    """

    key: str
    section: str
    kind: str | None
    type: str
    default: Any
    required: bool
    bounds: tuple[tuple[str, float], ...]
    choices: tuple[str, ...]
    unit: str | None
    description: str


def sections() -> tuple[str, ...]:
    """The sections of a scenario, in the schema's order (:data:`TOP_SECTION` first)."""
    return tuple(dict.fromkeys(r.section for r in scenario_keys()))


def scenario_keys(section: str | None = None) -> list[KeyRecord]:
    """Every key of a scenario, in the schema's order, or those of one ``section``.

    Raises ValueError for an unknown section, naming the allowed ones.
    """
    records: list[KeyRecord] = []
    for name, info in Scenario.model_fields.items():
        nested = _model(info.annotation) is not None or _variants(info) is not None
        records += _field_keys(info.alias or name, info, name if nested else TOP_SECTION, None)
    if section is None:
        return records
    chosen = [r for r in records if r.section == section]
    if not chosen:
        allowed = ", ".join(dict.fromkeys(r.section for r in records))
        raise ValueError(f"unknown section {section!r}; allowed: {allowed}")
    return chosen


def _field_keys(key: str, info: FieldInfo, section: str, kind: str | None,
                choices: tuple[str, ...] = ()) -> list[KeyRecord]:
    variants = _variants(info)
    if variants is not None:  # a section with kinds: its kind, then each kind's keys
        default = info.get_default(call_default_factory=True)
        records = [KeyRecord(f"{key}.kind", section, kind, "choice", default.kind, False, (),
                             tuple(variants), None, info.description or "")]
        for tag, model in variants.items():
            records += _model_keys(model, key, section, tag, skip=("kind",))
        return records
    model = _model(info.annotation)
    if model is not None:
        records = _model_keys(model, key, section, kind)
        if model in STAGE_BASES.values():   # then each part's own keys, of its section
            for tag, own in stage_sections(model.stage).items():
                if own is not model:
                    records += _model_keys(own, key, section, tag, skip=tuple(model.model_fields))
        return records
    record = _leaf(key, info, section, kind, choices)
    item = _list_item_model(info.annotation)
    if item is None:
        return [record]
    return [record] + _model_keys(item, f"{key}[]", section, kind)


def _model_keys(model: type[BaseModel], prefix: str, section: str, kind: str | None,
                skip: tuple[str, ...] = ()) -> list[KeyRecord]:
    records: list[KeyRecord] = []
    for name, info in model.model_fields.items():
        if name in skip:
            continue
        choices = ()
        if name == getattr(model, "choice_key", None):  # the key that names a stage's part
            choices = registered_kinds(model.stage)
        records += _field_keys(f"{prefix}.{info.alias or name}", info, section, kind, choices)
    return records


def _leaf(key: str, info: FieldInfo, section: str, kind: str | None,
          choices: tuple[str, ...]) -> KeyRecord:
    annotation = info.annotation
    required = info.is_required()
    default = None if required else _plain(info.get_default(call_default_factory=True))
    extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
    return KeyRecord(
        key=key, section=section, kind=kind,
        type="choice" if choices else _type_text(annotation), default=default,
        required=required, bounds=_bounds(annotation, info.metadata),
        choices=choices or _literals(annotation), unit=extra.get("unit"),
        description=info.description or "")


# --- reading annotations -----------------------------------------------------------------------

def _bare(annotation: Any) -> Any:
    while get_origin(annotation) is Annotated:
        annotation = get_args(annotation)[0]
    return annotation


def _is_union(annotation: Any) -> bool:
    return get_origin(annotation) in (Union, types.UnionType)


def _model(annotation: Any) -> type[BaseModel] | None:
    """The section a field holds (not a union of several, not a list of them)."""
    annotation = _bare(annotation)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel) \
            and not issubclass(annotation, (ControllerSection, LeaderSection)):
        return annotation
    return None


def _variants(info: FieldInfo) -> dict[str, type[BaseModel]] | None:
    """The kinds of a section with kinds and their models: the registered controller or
    trajectory sections, or the members of a union of models told apart by a literal
    ``kind``."""
    annotation = _bare(info.annotation)
    if isinstance(annotation, type) and issubclass(annotation, ControllerSection):
        return controller_sections()
    if isinstance(annotation, type) and issubclass(annotation, LeaderSection):
        return leader_sections()
    if not _is_union(annotation):
        return None
    members = [_bare(m) for m in get_args(annotation)]
    if not all(isinstance(m, type) and issubclass(m, BaseModel) and "kind" in m.model_fields
               for m in members):
        return None
    return {_literals(m.model_fields["kind"].annotation)[0]: m for m in members}


def _list_item_model(annotation: Any) -> type[BaseModel] | None:
    annotation = _bare(annotation)
    if get_origin(annotation) is list:
        return _model(get_args(annotation)[0])
    return None


def _literals(annotation: Any) -> tuple[str, ...]:
    annotation = _bare(annotation)
    if get_origin(annotation) is Literal:
        return tuple(str(v) for v in get_args(annotation))
    if _is_union(annotation):
        return tuple(v for m in get_args(annotation) for v in _literals(m))
    return ()


_NAMES = {bool: "boolean", int: "integer", float: "number", str: "string",
          type(None): "null"}


def _type_text(annotation: Any) -> str:
    annotation = _bare(annotation)
    if annotation in _NAMES:
        return _NAMES[annotation]
    origin, args = get_origin(annotation), get_args(annotation)
    if origin is Literal:
        return "choice"
    if _is_union(annotation):
        return " or ".join(dict.fromkeys(_type_text(m) for m in args))
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"list of {_plural(_type_text(args[0]))}"
        items = set(map(_type_text, args))
        return f"list of {len(args)} {_plural(items.pop())}" if len(items) == 1 else "list"
    if origin is list:
        return f"list of {_plural(_type_text(args[0]))}"
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return "mapping"
    return getattr(annotation, "__name__", str(annotation))


def _plural(name: str) -> str:
    head, _, rest = name.partition(" ")
    return f"{head}s {rest}".rstrip()


def _bounds(annotation: Any, metadata: list) -> tuple[tuple[str, float], ...]:
    found: dict[str, float] = {}
    for item in [*metadata, *_metadata_in(annotation)]:
        for inner in (item.metadata if isinstance(item, FieldInfo) else [item]):
            for cls, op, attr in _BOUND_TYPES:
                if isinstance(inner, cls):
                    found.setdefault(op, getattr(inner, attr))
    order = (">", ">=", "<", "<=")
    return tuple((op, found[op]) for op in order if op in found)


def _metadata_in(annotation: Any) -> list:
    """The ``Annotated`` metadata anywhere inside a type (through unions, tuples, lists)."""
    out = []
    if get_origin(annotation) is Annotated:
        out += list(annotation.__metadata__)
        annotation = get_args(annotation)[0]
    for arg in get_args(annotation):
        if arg is not Ellipsis and not isinstance(arg, str):
            out += _metadata_in(arg)
    return out


def _plain(value: Any) -> Any:
    """A default as a YAML/JSON value."""
    if isinstance(value, BaseModel):
        return value.model_dump(mode="json", by_alias=True)
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    return value
