"""Scenario files: loading, ``extends``, dotted overrides, validation, the shipped registry.

A scenario is a YAML mapping of the sections of :class:`~quadpayload.config.schema.Scenario`.
A file may start from another with ``extends: <shipped id or path>``; its own keys are merged
over it. Keys of another controller kind are dropped where inherited and refused where typed
(:mod:`quadpayload.config.given`).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, get_args, get_origin

import yaml
from pydantic import BaseModel, Tag, ValidationError

from quadpayload.config.given import check_given, given_keys
from quadpayload.config.leader import LeaderSection, leader_sections
from quadpayload.config.parts import ControllerSection, check_parts, controller_sections
from quadpayload.config.schema import InitialState, Scenario
from quadpayload.config.yamlio import load_yaml


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the field and what is allowed."""


def shipped_ids() -> list[str]:
    """Ids of the scenarios that ship with the package."""
    root = resources.files("quadpayload.config") / "scenarios"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def read_yaml_mapping(text: str, origin: str, what: str = "a scenario",
                      holds: str = "sections") -> dict[str, Any]:
    """The mapping of a YAML document (an empty one is ``{}``); ScenarioError naming the line
    and column of a syntax error, or saying that the document is not a mapping."""
    try:
        data = load_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        start = getattr(exc, "context_mark", None)
        if start is not None and mark is not None and start.line != mark.line:
            # e.g. an unclosed bracket is only noticed on a later line: name both
            problem += f" ({getattr(exc, 'context', None) or 'started'} at line {start.line + 1})"
        raise ScenarioError(f"{origin}: YAML syntax error{where}: {problem}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ScenarioError(f"{origin}: {what} must be a mapping of {holds}, "
                            f"got {type(data).__name__}")
    return data


def _read(source: str | Path, base_dir: Path | None = None
          ) -> tuple[dict[str, Any], str, str, Path | None]:
    """The own mapping of a shipped id or a YAML path (``extends`` still in it), its origin for
    messages, what identifies it in an ``extends`` chain, and the folder of a file (None for a
    shipped id).

    A relative path is looked up in ``base_dir`` first (the folder of the file that extends it),
    then in the working directory.
    """
    source = str(source)
    if source in shipped_ids():
        text = (resources.files("quadpayload.config") / "scenarios" / f"{source}.yaml").read_text()
        return read_yaml_mapping(text, f"scenario '{source}'"), f"scenario '{source}'", source, None
    path = Path(source)
    if base_dir is not None and not path.is_absolute() and (base_dir / path).is_file():
        path = base_dir / path
    if not path.is_file():
        raise ScenarioError(f"scenario '{source}': no such file, and not a shipped id "
                            f"(shipped: {', '.join(shipped_ids())})")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read the scenario file: {exc}") from None
    return read_yaml_mapping(text, str(path)), str(path), str(path.resolve()), path.parent


def _raw(source: str | Path, seen: tuple[tuple[str, str], ...] = (),
         base_dir: Path | None = None) -> dict[str, Any]:
    """The merged mapping of a shipped id or a YAML path, ``extends`` resolved."""
    data, origin, key, here = _read(source, base_dir)
    if key in (k for k, _ in seen):
        chain = " -> ".join([name for _, name in seen] + [str(source)])
        raise ScenarioError(f"{origin}: 'extends' forms a cycle: {chain}")
    return _extended(data, seen + ((key, str(source)),), here)


def _extended(data: dict[str, Any], seen: tuple[tuple[str, str], ...] = (),
              here: Path | None = None) -> dict[str, Any]:
    """A scenario's own mapping merged over its ``extends`` (found from folder ``here``)."""
    data = dict(data)
    base = data.pop("extends", None)
    if base is None:
        return copy.deepcopy(data)
    return deep_merge(_raw(base, seen, here), data)


def deep_merge(base: dict, over: dict) -> dict:
    """``over`` merged into a copy of ``base``; mappings merge, everything else replaces."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def dotted_slot(data: dict, key: str, *, create: bool = False) -> tuple[dict | list, str | int]:
    """The container and the last part of dotted ``key`` in a scenario mapping, so that
    ``node[last]`` is the key's value: ``'a.b'`` is ``data['a']['b']``, and a part that is an
    integer indexes a list (``initial.quad_positions.0.1``).

    Without ``create`` every part must exist (a resolved scenario); with it, missing or null
    sections on the way are created (the overrides of a file that leaves sections out). Raises
    KeyError with the reason.
    """
    parts = key.split(".")
    if not all(parts):
        raise KeyError("empty part in the dotted key")
    node: Any = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, dict):
            if part not in node and not create:
                have = ", ".join(str(k) for k in node)
                where = ".".join(parts[:depth]) or "the scenario"
                raise KeyError(f"'{part}' is not a field of {where} (it has: {have})")
            if last:
                return node, part
            nxt = node.get(part)
            if nxt is None and create:
                nxt = node[part] = {}
            node = nxt
        elif isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise KeyError(f"'{part}' is not an index of {'.'.join(parts[:depth])} "
                               f"(a list of {len(node)})")
            if last:
                return node, int(part)
            node = node[int(part)]
        else:
            raise KeyError(f"'{parts[depth - 1]}' is a value, not a section or list")
    raise KeyError("empty key")


def set_dotted(data: dict, key: str, value: Any, *, create: bool = True) -> None:
    """Set the value of dotted ``key`` (:func:`dotted_slot`): ``data['a']['b'] = value`` for
    ``key = 'a.b'``, creating sections on the way unless ``create`` is false."""
    try:
        node, last = dotted_slot(data, key, create=create)
    except KeyError as exc:
        raise ScenarioError(f"--set {key}: {exc.args[0]}") from None
    node[last] = value


def parse_overrides(pairs: list[str] | None) -> dict[str, Any]:
    """``["a.b=1", "c=[1, 2]"]`` -> ``{"a.b": 1, "c": [1, 2]}``; values are parsed as YAML."""
    out: dict[str, Any] = {}
    for pair in pairs or []:
        if "=" not in pair:
            raise ScenarioError(f"--set {pair}: expected KEY=VALUE")
        key, text = pair.split("=", 1)
        out[key.strip()] = (read_yaml_mapping(f"v: {text}", f"--set {key}")["v"] if text.strip()
                            else None)
    return out


@dataclass
class _Slot:
    """What the next part of an error location can be, below a field: a field of one of
    ``models``, the tag of a tagged union member (``tags``: tag -> that member's slot), or, below
    a mapping, a key (then ``values`` is the annotation of the mapping's values)."""

    models: list[type[BaseModel]] = field(default_factory=list)
    tags: dict[str, _Slot] = field(default_factory=dict)
    values: Any = None


def _slot(annotation: Any) -> _Slot:
    """The slot below a field of this annotation (through Annotated, Union, list, dict)."""
    if annotation is ControllerSection:  # the section of whichever controller is registered
        return _Slot(list(controller_sections().values()))
    if annotation is LeaderSection:  # and of whichever trajectory
        return _Slot(list(leader_sections().values()))
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return _Slot([annotation])
    args = get_args(annotation)
    if get_origin(annotation) is dict:
        return _Slot(values=args[1] if len(args) == 2 else Any)
    if get_origin(annotation) is Annotated:
        inner = _slot(args[0])
        tag = next((a.tag for a in args[1:] if isinstance(a, Tag)), None)
        return inner if tag is None else _Slot(inner.models, {tag: inner}, inner.values)
    out = _Slot()
    for arg in args:
        sub = _slot(arg)
        out.models += sub.models
        out.tags.update(sub.tags)
        out.values = out.values if out.values is not None else sub.values
    return out


def _split_loc(loc: tuple, model: type[BaseModel]) -> tuple[str, str | None, str]:
    """An error location as (dotted field path, union alternative or None, path inside it).

    Pydantic puts the tag of a union member into the location (``controller.eta.
    constrained-float``, ``leader.circle.radius``, ``vary.payload.mass.uniform.uniform.low``);
    these are not keys a user can write, so a discriminated member's tag is dropped and a plain
    union's tag is returned separately. The key of a mapping field stays in the path.
    """
    path: list[str] = []
    inner: list[str] = []
    tag = None
    slot = _Slot([model])
    for part in loc:
        out = inner if tag is not None else path
        if isinstance(part, int):
            out.append(f"item {part + 1}" if tag is not None else str(part))
            continue
        if tag is None and slot.values is not None:  # a key of a mapping field
            out.append(part)
            slot = _slot(slot.values)
            continue
        if part in slot.tags:  # a tagged member ('uniform' of a vary entry): not part of the key
            slot = slot.tags[part]
            continue
        models = slot.models
        owner = next((m for m in models if any(part in (name, f.alias)
                                               for name, f in m.model_fields.items())), None)
        if owner is not None:
            name = next(n for n, f in owner.model_fields.items() if part in (n, f.alias))
            out.append(part)
            slot = _slot(owner.model_fields[name].annotation)
            continue
        chosen = [m for m in models if "kind" in m.model_fields
                  and part in get_args(m.model_fields["kind"].annotation)]
        if chosen:  # a member discriminated by its 'kind': not part of the key
            slot = _Slot(chosen)
        elif models or tag is not None:  # a key this section does not have
            out.append(part)
            slot = _Slot()
        else:  # inside a plain field: the tag of one member of its union
            tag = part
    return ".".join(path), tag, ": ".join(inner)


def _form(tag: str) -> str:
    """A union member's tag in words (``tuple[constrained-float, ...]`` -> a list of 4)."""
    if tag.startswith(("tuple[", "list[")):
        depth, items = 0, 1
        for ch in tag[tag.index("[") + 1:-1]:
            depth += ch in "[("
            depth -= ch in "])"
            items += ch == "," and depth == 0
        if tag.startswith("list[") or tag.endswith("...]"):
            return "a list"
        return f"a list of {items}"
    if tag.startswith("function-"):  # a validated type: name the type it wraps
        tag = tag.rstrip("]").rsplit(" ", 1)[-1].rsplit("[", 1)[-1]
    names = {"float": "a number", "int": "an integer", "str": "a string", "bool": "true/false",
             "none": "null"}
    return names.get(tag.removeprefix("constrained-"), tag)


def format_validation_error(exc: ValidationError, origin: str,
                            model: type[BaseModel] = Scenario, what: str = "scenario") -> str:
    """The errors of validating ``model`` (a scenario, a sweep file), one line each: the dotted
    key a user writes, what is wrong, and the value given."""
    lines: list[str] = []
    alternatives: dict[str, list[tuple[str, str]]] = {}
    given_at: dict[str, Any] = {}
    for err in exc.errors():
        loc, tag, inner = _split_loc(err["loc"], model)
        msg = err["msg"].removeprefix("Value error, ")
        given = err.get("input")
        if err["type"] == "extra_forbidden":
            msg = "unknown key (not a field of this section)"
        elif err["type"] == "missing":
            msg = "missing"
        elif err["type"] == "union_tag_invalid":
            loc = f"{loc}.kind" if loc else "kind"
            msg, given = f"must be one of {err['ctx']['expected_tags']}", err["ctx"]["tag"]
        elif err["type"] == "union_tag_not_found":
            msg = "must be a mapping with a 'kind'"
        shown = "" if err["type"] in ("extra_forbidden", "missing") or isinstance(given, dict) \
            else f" (got {given!r})"
        if tag is not None:
            # one alternative of a union (e.g. eta: a number or a list of 4): collected below
            given_at.setdefault(loc, given)
            where = f"{inner}: " if inner else ""
            alternatives.setdefault(loc, []).append((_form(tag), f"{where}{msg}"))
            if loc not in lines:
                lines.append(loc)
            continue
        if loc and msg.startswith((f"{loc}.", f"{loc}:", f"{loc} ")):
            loc = ""  # a section-level check whose message already names the field
        lines.append(f"{loc}: {msg}{shown}" if loc else f"{msg}{shown}")
    for i, line in enumerate(lines):
        if line in alternatives:
            forms: dict[str, list[str]] = {}
            for form, msg in alternatives[line]:
                forms.setdefault(form, []).append(msg)
            allowed = " or ".join(forms)
            why = "; ".join(f"as {form}: {', '.join(msgs)}" for form, msgs in forms.items())
            lines[i] = f"{line}: must be {allowed} (got {given_at[line]!r}); {why}"
    return f"{origin}: invalid {what}\n  " + "\n  ".join(lines)


def validate(data: dict[str, Any], origin: str = "scenario") -> Scenario:
    """The validated scenario: the schema, then the checks of every part it selects
    (``check(scenario, parts)``, config/parts.py)."""
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(format_validation_error(exc, origin)) from None
    try:
        check_parts(scenario)
    except ValueError as exc:  # ScenarioError included
        raise ScenarioError(f"{origin}: {exc}") from None
    return scenario


def load_scenario(source: str | Path | dict, overrides: dict[str, Any] | None = None) -> Scenario:
    """Load, merge and validate a scenario.

    Parameters
    ----------
    source : shipped id (``quadpayload scenarios``), path to a YAML file, or a mapping.
    overrides : dotted keys to values, e.g. ``{"controller.kind": "nsmc", "sim.t_final": 10}``.
        An override of ``formation.n`` drops inherited ``initial.quad_positions`` of another
        length (every quad then starts on the ground under its formation position), unless the
        overrides set the positions too.

    Keys of another controller kind than the one selected are dropped where the scenario
    inherits them through ``extends``, and refused where they are typed: in the overrides, in
    the mapping, or in the file (a YAML path; a shipped id is a base, not typed by the user).
    """
    return validate(*merged_scenario(source, overrides))


def merged_scenario(source: str | Path | dict, overrides: dict[str, Any] | None = None
                    ) -> tuple[dict[str, Any], str]:
    """The mapping that :func:`load_scenario` validates (``extends`` and ``overrides`` applied,
    the typed keys checked) and its origin for messages."""
    if not isinstance(source, (str, Path, dict)):
        raise ScenarioError(f"a scenario is a shipped id, a YAML path or a mapping, got "
                            f"{type(source).__name__}")
    if overrides is not None and not (isinstance(overrides, dict)
                                      and all(isinstance(k, str) for k in overrides)):
        raise ScenarioError("overrides: a mapping of dotted keys (str) to values, e.g. "
                            "{'sim.t_final': 10}")
    overrides = overrides or {}
    if isinstance(source, dict):
        own, origin = source, "scenario"
        data = _extended(source)
    else:
        own, _, ident, here = _read(source)
        data, origin = _extended(own, ((ident, str(source)),), here), f"scenario '{source}'"
        data.setdefault("name", Path(str(source)).stem)
        if here is None:  # a shipped scenario: its keys are a base, not typed by the user
            own = {}
    for key, value in overrides.items():
        set_dotted(data, key, value)
    _fit_start_to_team(data, overrides)
    try:
        check_given(data, given_keys(own, overrides))
    except ValueError as exc:
        raise ScenarioError(f"{origin}: {exc}") from None
    return data, origin


def _fit_start_to_team(data: dict, overrides: dict[str, Any]) -> None:
    """Drop inherited start positions that an override of ``formation.n`` no longer fits."""
    if "formation.n" not in overrides or "initial.quad_positions" in overrides:
        return
    initial = data.setdefault("initial", {})
    n = overrides["formation.n"]
    if not isinstance(initial, dict) or not isinstance(n, int):
        return
    positions = initial.get("quad_positions",
                            InitialState.model_fields["quad_positions"].default)
    if isinstance(positions, list) and len(positions) != n:
        initial["quad_positions"] = None


def scenario_yaml(scenario: Scenario) -> str:
    """The fully resolved scenario as YAML (what ``quadpayload show`` prints)."""
    data = scenario.model_dump(mode="json", by_alias=True)
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def scenario_from_yaml(text: str | None) -> Scenario | None:
    """The scenario of a result (its ``scenario`` attribute, as :func:`scenario_yaml` wrote it);
    None when ``text`` is empty or not a valid scenario (a foreign file: callers work without)."""
    if not text:
        return None
    try:
        return Scenario.model_validate(load_yaml(text))
    except (yaml.YAMLError, ValidationError):
        return None
