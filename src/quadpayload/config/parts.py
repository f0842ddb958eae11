"""The parts a scenario selects, one per stage: the kinds each stage knows (from the one
registry of parts, config/registry.py), the checks of the selected parts, the ``reference`` /
``plant`` / ``sensors`` / ``actuators`` / ``environment`` sections that name a registered part
with their keys (and those of the part's own section, a subclass of the stage's that the part
declares), and the ``controller`` section, whose keys are those of the
registered controller it names.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, ClassVar, Literal

from pydantic import (
    BeforeValidator,
    ConfigDict,
    Field,
    SerializeAsAny,
    field_validator,
    model_serializer,
    model_validator,
)

from quadpayload.config import registry
from quadpayload.config.fields import (
    NonNegFloat,
    PositiveFloat,
    Section,
    quantity,
)
from quadpayload.config.sensing import (
    AttitudeChannel,
    NeighboursChannel,
    PositionChannel,
    RatesChannel,
    SensorPreset,
    VelocityChannel,
    check_section,
    model_as_null,
    model_from_preset,
)
from quadpayload.config.wind import WindConfig

if TYPE_CHECKING:  # the scenario holds these sections; only its type is named here
    from quadpayload.config.schema import Scenario

# the order of the parts' checks at validation: the controller's first (its gains), the
# reference's last
_CHECK_ORDER = ("controller", "plant", "sensors", "actuators", "environment", "reference")
_FAULTS = {"cable": "a cable break", "rotor": "a rotor fault", "sensor": "a sensor dropout"}


def kind_key(section: str) -> str:
    """The key that names the kind of ``section`` (``controller.kind``, ``plant.model``,
    ``leader.kind``): a stage section's choice key, else ``kind``."""
    base = STAGE_BASES.get(section)
    return f"{section}.{base.choice_key if base is not None else 'kind'}"


def check_parts(scenario: Scenario) -> None:
    """Refuse (``ValueError`` naming the keys) a scenario that its parts cannot be built for:
    a fault that none of the selected parts applies (their ``faults``), then every selected
    part's ``check(scenario, parts)`` with the selected parts."""
    parts = registry.selected_parts(scenario)
    for k, fault in enumerate(scenario.faults):
        if any(fault.kind in part.faults for part in parts.values()):
            continue
        chosen = registry.selection(scenario)
        needs = sorted({(part.stage, part.kind) for stage in registry.STAGES
                        for part in registry.parts(stage).values() if fault.kind in part.faults})
        what = _FAULTS.get(fault.kind, f"a {fault.kind} fault")
        need = " or ".join(f"{kind_key(st)}: {kind}" for st, kind in needs) or \
            "a part that applies it (none is registered)"
        given = "; ".join(f"{kind_key(st)} is {chosen[st]!r}" for st in dict(needs))
        raise ValueError(f"faults.{k}.kind: {what} needs {need}"
                         + (f" ({given})" if given else ""))
    for stage in _CHECK_ORDER:
        parts[stage].check(scenario, parts)


def registered_kinds(stage: str) -> tuple[str, ...]:
    """The kinds registered for ``stage``, the package's own first."""
    return registry.kinds(stage)


def _registered(stage: str, kind: str) -> str:
    known = registered_kinds(stage)
    if kind not in known:
        raise ValueError(f"{kind!r} is not a registered {stage} part; allowed: "
                         f"{', '.join(repr(k) for k in known)}")
    return kind


def _chosen(section: type[Section], data: dict) -> str:
    """The kind that the mapping ``data`` of ``section`` names by its choice key, the key's
    default where it is absent or null."""
    value = data.get(section.choice_key)
    return section.model_fields[section.choice_key].default if value is None else value


class _StageChoice(Section):
    """A section whose ``model`` names a registered part of ``stage`` (stages.py). A part may
    declare a subclass of it as its ``section``, with keys of its own: selecting the part
    validates the section with that class (:func:`stage_sections`)."""

    stage: ClassVar[str] = ""
    choice_key: ClassVar[str] = "model"  # the key that names the part
    model: str

    @field_validator("model")
    @classmethod
    def _known(cls, value):
        return _registered(cls.stage, value)

    @classmethod
    def selected(cls, data: dict) -> str:
        """The kind a mapping of this section selects (its default where ``model`` is absent
        or null)."""
        return _chosen(cls, data)


class ReferenceConfig(Section):
    """The reference stage: ``kind`` names a registered reference part (formation: the
    leader's trajectory and the formation, eqs. 3-7)."""

    stage: ClassVar[str] = "reference"
    choice_key: ClassVar[str] = "kind"
    kind: str = Field("formation", description="a registered reference part; formation: the "
                                               "leader's trajectory and the circular "
                                               "formation around it (eqs. 3-7)")
    smooth_start: NonNegFloat = quantity(
        0.0, "s", "blend every quad's reference (and the payload's) from its initial state to "
                  "the formation trajectory with a quintic over this time; 0: the paper's step "
                  "start")

    @field_validator("kind")
    @classmethod
    def _known(cls, value):
        return _registered(cls.stage, value)

    @classmethod
    def selected(cls, data: dict) -> str:
        """The kind a mapping of this section selects (``formation`` where ``kind`` is absent
        or null)."""
        return _chosen(cls, data)


class PlantConfig(_StageChoice):
    """The plant; a part's own keys are in its section (P1's force mapping: plant.model paper;
    the rigid payload's: plant.model rigid, docs/model.md, Rigid payload)."""

    stage = "plant"
    model: str = Field(
        "paper", description="paper: P1, eq. 8; cable: P2, the physical cable plant; rigid: "
                             "P2's cables under a rigid-body payload")
    y_sign: Literal["rotation", "paper"] = Field(
        "rotation", description="R2: s_y = -1 (ZYX rotation) or +1 (printed)")
    omega_r: Literal["zero", "rotors"] = Field(
        "zero", description="R3: Omega_r = 0, or from the rotor speeds")


class SensorsConfig(_StageChoice):
    """What the controller sees (docs/sensors.md): ``preset`` sets the noise, bias and rate of
    every channel group, and a group's own keys override it. ``ideal``: the true state."""

    stage = "sensors"
    model: str = Field(
        "ideal", description="a registered sensors part; ideal: the true state; noisy: noise "
                             "and bias of the preset and the group keys; absent or null: ideal "
                             "for the perfect preset without group keys, else noisy")
    preset: SensorPreset = Field(
        "perfect", description="perfect: the true state; mocap: motion capture (millimetres, "
                               "100 Hz); gps: GNSS/INS (decimetres at 10 Hz, attitude and "
                               "rates at 200 Hz)")
    rate: PositiveFloat | None = quantity(
        None, "Hz", "measurement rate of every group without its own; null: the preset's "
                    "(perfect: one sample per sim.dt)")
    filter_time_constant: PositiveFloat | None = quantity(
        None, "s", "time constant of a first-order digital filter on every group without its "
                   "own; null: unfiltered")
    position: PositionChannel = PositionChannel()
    velocity: VelocityChannel = VelocityChannel()
    attitude: AttitudeChannel = AttitudeChannel()
    rates: RatesChannel = RatesChannel()
    neighbours: NeighboursChannel = NeighboursChannel()

    @model_validator(mode="before")
    @classmethod
    def _model_from_preset(cls, data):
        return model_from_preset(data)

    @classmethod
    def selected(cls, data: dict) -> str:
        return model_from_preset(data)["model"]

    @model_validator(mode="after")
    def _levels_need_noise(self):
        check_section(self)
        return self

    @model_serializer(mode="wrap")
    def _model_as_null(self, handler):
        return model_as_null(handler(self))


class ActuatorsConfig(_StageChoice):
    """From commanded to applied inputs (``ideal``: u passed through; ``rotors``: four rotor
    forces per quad with limits and lag, eq. 2, its keys in its section). The force limit is
    every model's: the rotors saturate there, and every model's rotor-demand metrics measure
    against it. Defaults: PX4's simulation-in-hardware 1 kg quad (docs/model.md)."""

    stage = "actuators"
    model: str = Field("ideal", description="a registered actuators part; ideal: u passed "
                                            "through; rotors: rotor forces with limits and lag")
    thrust_to_weight: PositiveFloat = quantity(
        2.0, "1", "the four rotors' full thrust over each quad's share of the hover load on "
                  "the plant in use, f_max = thrust_to_weight x share / 4 (PX4's 1 kg "
                  "simulated quad: 2.04); rotors saturate there, and every model's metrics "
                  "measure the rotor demand against it", gt=1.0)
    f_max: PositiveFloat | None = quantity(
        None, "N", "the force limit of one rotor (null: from thrust_to_weight), of the rotors "
                   "and of every model's rotor-demand metrics")


class EnvironmentConfig(_StageChoice):
    """Forces of the surroundings on the quads and the payload (``none``: still air)."""

    stage = "environment"
    model: str = Field("none", description="a registered environment part; none: still air, "
                                            "wind: the wind of environment.wind; absent or "
                                            "null: wind when a wind key is set, else none")
    wind: WindConfig = Field(WindConfig(), description="the wind (environment.model: wind)")

    @model_validator(mode="before")
    @classmethod
    def _model_from_wind(cls, data):
        if not isinstance(data, dict) or data.get("model") is not None:
            return data
        return {**data, "model": _environment_of(data)}

    @classmethod
    def selected(cls, data: dict) -> str:
        return _environment_of(data) if data.get("model") is None else data["model"]

    @model_serializer(mode="wrap")
    def _model_as_null(self, handler):
        dumped = handler(self)
        if isinstance(dumped, dict) and dumped.get("model") == _environment_of(dumped):
            return {**dumped, "model": None}
        return dumped

    @model_validator(mode="after")
    def _wind_needs_its_model(self):
        if self.model != "wind" and self.wind != WindConfig():
            raise ValueError(f"environment.wind: set environment.model to 'wind' (or leave it out) "
                             f"to use it "
                             f"(environment.model is {self.model!r})")
        return self


def _environment_of(data: dict) -> str:
    """The part an environment mapping selects without ``model``: ``wind`` when its wind
    differs from still air, else ``none`` (an invalid wind selects ``wind``, whose own checks
    then name the key)."""
    wind = data.get("wind")
    if wind is None:
        return "none"
    try:
        calm = WindConfig.model_validate(wind) == WindConfig()
    except ValueError:
        return "wind"
    return "none" if calm else "wind"


# the sections of the stages whose parts may bring keys of their own (Part.section)
STAGE_BASES: dict[str, type[Section]] = {
    c.stage: c for c in (ReferenceConfig, PlantConfig, SensorsConfig, ActuatorsConfig,
                         EnvironmentConfig)}


def stage_sections(stage: str) -> dict[str, type[Section]]:
    """The registered kinds of ``stage`` (a stage of :data:`STAGE_BASES`) and their sections:
    each part's ``section``, or the stage's own where it declares none."""
    base = STAGE_BASES[stage]
    return {kind: getattr(part, "section", None) or base
            for kind, part in registry.parts(stage).items()}


def _stage_section(stage: str):
    """The before-validator of a stage's section: the mapping validated by the section of the
    part it selects, without the keys of other parts' sections (:func:`foreign_keys`)."""
    base = STAGE_BASES[stage]

    def choose(value):
        if isinstance(value, base) or not isinstance(value, dict):
            return value   # the base section refuses what is not a mapping
        kind = base.selected(value)
        # an unknown kind, or a value that is no kind: refused by the base section's model
        section = stage_sections(stage).get(kind, base) if isinstance(kind, str) else base
        dropped = foreign_keys(value, stage)
        return section.model_validate({k: v for k, v in value.items() if k not in dropped})
    return choose


def default_section(stage: str) -> Section:
    """A stage's section with every default: that of the part its default kind names."""
    return _stage_section(stage)({})


def stage_field(stage: str, description: str):
    """The scenario's field of ``stage``'s section: its default part's section by default."""
    return Field(default_factory=lambda: default_section(stage), description=description)


PlantSection = Annotated[SerializeAsAny[PlantConfig], BeforeValidator(_stage_section("plant"))]
SensorsSection = Annotated[SerializeAsAny[SensorsConfig],
                           BeforeValidator(_stage_section("sensors"))]
ReferenceSection = Annotated[SerializeAsAny[ReferenceConfig],
                             BeforeValidator(_stage_section("reference"))]
ActuatorsSection = Annotated[SerializeAsAny[ActuatorsConfig],
                             BeforeValidator(_stage_section("actuators"))]
EnvironmentSection = Annotated[SerializeAsAny[EnvironmentConfig],
                               BeforeValidator(_stage_section("environment"))]


class ControllerSection(Section):
    """Base of every controller's configuration section (``controller:`` in a scenario).

    Each controller module declares its own subclass, with its own keys, as its part's
    ``section`` (:func:`quadpayload.core.stages.register` registers both); ``controller.kind``
    selects the section.
    Keys that belong to another registered controller are dropped (:func:`foreign_keys`: a
    scenario or a sweep can switch ``controller.kind`` on a base that sets another controller's
    keys), unless the user typed them (``config.given``); keys that no controller knows are
    refused.
    """

    kind: str

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False,
                              populate_by_name=True)

    @classmethod
    def check_scenario(cls, scenario: Scenario) -> None:
        """Refuse (``ScenarioError``) a scenario that this controller cannot be built for, from
        keys of several sections (e.g. gains that depend on the plant and the leader). Runs at
        validation, from the controller part's ``check``, so that bad input is refused before
        anything runs."""


DEFAULT_CONTROLLER = "smc_known"


def controller_sections() -> dict[str, type[ControllerSection]]:
    """Registered controller kinds and their sections (each controller part's ``section``; the
    package's own are loaded first)."""
    return {kind: part.section for kind, part in registry.parts("controller").items()}


def _section_keys(section: type[Section]) -> set[str]:
    keys = set()
    for name, f in section.model_fields.items():
        keys.add(name)
        if f.alias:
            keys.add(f.alias)
    return keys


def sections_of(stage: str) -> dict[str, type[Section]]:
    """The registered kinds of ``stage`` and their sections: the controllers', or those of a
    stage of :data:`STAGE_BASES`."""
    return controller_sections() if stage == "controller" else stage_sections(stage)


def selected_kind(stage: str, value) -> str | None:
    """The kind that the mapping ``value`` of section ``stage`` selects; None for a value that
    is not a mapping."""
    if not isinstance(value, dict):
        return None
    if stage == "controller":
        return value.get("kind", DEFAULT_CONTROLLER)
    return STAGE_BASES[stage].selected(value)


def foreign_keys(value, stage: str = "controller") -> list[str]:
    """The keys of a section's mapping (``controller``, or a stage of :data:`STAGE_BASES`) that
    the part it selects does not have but another registered part of the stage does:
    validation drops them. [] for a value that is not a mapping or whose kind is not
    registered (validation refuses those)."""
    sections = sections_of(stage)
    kind = selected_kind(stage, value)
    if not isinstance(kind, str) or kind not in sections:
        return []
    own = _section_keys(sections[kind])
    others = set().union(*(_section_keys(s) for k, s in sections.items() if k != kind))
    return [k for k in value if k not in own and k in others]


def _controller_section(value):
    if isinstance(value, ControllerSection):
        return value
    if not isinstance(value, dict):
        return value    # the union of sections refuses it with pydantic's own message
    sections = controller_sections()
    kind = value.get("kind", DEFAULT_CONTROLLER)
    if not isinstance(kind, str) or kind not in sections:
        raise ValueError(f"controller.kind: {kind!r} is not a registered controller; "
                         f"allowed: {', '.join(repr(k) for k in sections)}")
    dropped = foreign_keys(value)
    data = {k: v for k, v in value.items() if k not in dropped}
    data["kind"] = kind
    return sections[kind].model_validate(data)


def _default_controller() -> ControllerSection:
    return _controller_section({"kind": DEFAULT_CONTROLLER})


ControllerConfig = Annotated[SerializeAsAny[ControllerSection],
                             BeforeValidator(_controller_section)]
