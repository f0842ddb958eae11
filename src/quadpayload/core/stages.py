"""The closed loop as a fixed pipeline of stages, and the contract every part of a stage keeps.

::

    reference -> sensors -> controller -> actuators -> plant (+ environment forces)

A *part* is one implementation of one stage (the ``nsmc`` controller, the ``cable`` plant, the
``ideal`` sensors). It is one module that defines a subclass of a stage class below and
registers an instance with :func:`register`. A part declares, once, in its class:

- ``kind``: its name in a scenario (``controller.kind``, ``plant.model``, ...),
- ``section``: its configuration section, a pydantic model with its own keys: a controller's
  subclasses ``ControllerSection`` with a ``kind`` field of the same name (required); a part of
  another stage may bring keys of its own in a subclass of its stage's section
  (``ReferenceConfig``, ``PlantConfig``, ``SensorsConfig``, ``ActuatorsConfig``,
  ``EnvironmentConfig``; None: the stage's section as it is). The keys of one part's section
  are refused on a scenario that selects another, or dropped where inherited through
  ``extends``,
- ``params_type`` and ``params(scenario, context)``: its parameter bundle, a ``namedtuple``
  whose *class is the part's own*: numba types a named tuple by its class, so every combination
  of parts is a distinct signature of the engine's integrator, compiled (and cached on disk)
  once; by default filled by the bundle's field names (:func:`params_by_name`: a key of the
  part's section, or ``<section>_<key>`` of another),
- ``work(scenario, context)``: its scratch arrays, allocated once per run (a ``namedtuple`` too),
- ``n_states(scenario)`` and ``initial_states(...)``: its own states in the closed-loop state
  vector (plant, controller and actuators parts; see below),
- ``check(scenario, parts)``: refuses, at validation, a scenario it cannot be built for, given
  the other parts the scenario selects (by default ``check_scenario(scenario)``),
- ``diagnostics``: the per-quad quantities it logs (:class:`Diagnostic`: name, width, units),
- its compiled functions (``kernel(forceinline=True)``: compiled and cached on their own,
  inlined by LLVM), returned by the ``*_kernel`` methods that its stage declares in
  ``kernels`` (method name -> the kernel's positional parameters), or assigned to those names
  themselves where the kernel does not depend on the other parts (``control_kernel =
  _control``),
- its capabilities, the class attributes and methods of its stage that other parts query
  instead of its name (``Plant.has_payload``, ``Actuators.force_limit``, ``Part.faults``, ...).

The contract is checked where a part is declared, naming the class: when its class statement
runs (a missing kernel method, diagnostics without a kernel that fills them, no bundle type of
its own, a controller section of another kind; :class:`PartError`) and when it is registered (a
bundle type that another registered part owns, a kernel whose positional parameters do not
match its stage's declaration). The registry is :mod:`quadpayload.config.registry`, shared with
the configuration; :func:`unregister` takes a part out of both.

The closed-loop state vector is ``y = [plant | controller | actuators]``: the plant's
``n_plant`` states (the quads' 12 each first, layout.py), then the controller's ``n_z`` (the
NSMC's network weights), then the actuators' ``n_act`` (rotor forces). The engine integrates all
of them with one integrator; each part's kernel gets its own slice (``z``, ``x``) and writes its
rates into the matching slice of dy/dt. In sampled control the controller's rates are held
between samples (a digital law); the actuators' are evaluated at every stage (physics).

The engine calls the *generic* stage functions of :mod:`quadpayload.core.dispatch` (``control``,
``plant_derivative``, ...). Each one is a numba ``overload`` that looks up the part by the type
of its parameter bundle at compile time and calls that part's kernel: no integer codes, no
if-chains, and the engine imports no concrete part. The overloads compile as functions of their
own that LLVM must inline (``forceinline``), so the hot loop passes no bundle by value. Called
from Python (or with ``NUMBA_DISABLE_JIT=1``), the same generic functions dispatch on the
bundle's class at run time and call the same kernels.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from quadpayload.config import registry
from quadpayload.config.parts import STAGE_BASES, ControllerSection
from quadpayload.config.registry import STAGES
from quadpayload.core.numerics import kernel
from quadpayload.core.plugins import from_plugin

# kernel: the decorator of a part's compiled functions, here so that a part imports one module
__all__ = ["STAGES", "Actuators", "Controller", "Diagnostic", "Environment", "Part", "PartError",
           "Plant", "Reference", "Sensors", "get", "kernel", "kinds", "part_of", "register",
           "unregister"]


class PartError(TypeError):
    """A part that breaks the stage contract, raised when its class statement runs or when it
    is registered; the message names the class and what is wrong."""


@dataclass(frozen=True)
class Diagnostic:
    """One logged per-quad quantity: ``width`` values per quad and log row.

    ``dim`` names the dataset dimension of the values (``None`` for a scalar per quad);
    ``coords`` its labels (``width`` of them); ``flag``: the values are 0 or 1 (stored as int8).
    """

    name: str
    width: int = 1
    units: str = ""
    long_name: str = ""
    dim: str | None = None
    coords: tuple[str, ...] = ()
    flag: bool = False


def _name(cls) -> str:
    return f"{cls.__module__}.{cls.__qualname__} ({cls.stage} part {cls.kind!r})"


class Part:
    """Base of every stage part; see the module docstring for the contract."""

    stage: ClassVar[str] = ""
    kind: ClassVar[str] = ""
    params_type: ClassVar[type] = tuple
    label: ClassVar[str] = ""
    section: ClassVar[type | None] = None
    """The part's configuration section (see the module docstring)."""
    diagnostics: ClassVar[tuple[Diagnostic, ...]] = ()
    # the kernel methods of the stage: method name -> the kernel's positional parameters
    kernels: ClassVar[dict[str, tuple[str, ...]]] = {}
    # what the kernel methods take (a controller's: the plant part, to specialise on)
    kernel_args: ClassVar[tuple[str, ...]] = ()
    # the kernel methods a part may leave out when it is a pass-through part
    passthrough_kernels: ClassVar[tuple[str, ...]] = ()
    passthrough: ClassVar[bool] = False
    faults: ClassVar[tuple[str, ...]] = ()
    """Capability: the fault kinds (``faults[].kind``) this part applies; a scenario with a
    fault that none of its selected parts applies is refused."""
    # the keys that bound memory(): named when a run would not fit
    memory_keys: ClassVar[tuple[str, ...]] = ("sim.t_final",)
    # parts outside the package and its plugins are compiled without the on-disk cache by
    # default: the cache index pickles the parameter types by module name, which may not be
    # importable later (a plugin's module is: its entry point names it)
    cacheable: ClassVar[bool | None] = None

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.kind:  # a concrete part: its declarations are checked now, naming it
            _check_declaration(cls)

    def params(self, scenario, context: dict[str, Any]):
        """The parameter bundle: by default ``params_type`` filled by its field names
        (:func:`params_by_name`); a part whose bundle holds derived values overrides it."""
        return params_by_name(self, scenario)

    def work(self, scenario, context: dict[str, Any]):
        return ()

    def n_states(self, scenario) -> int:
        return 0

    def initial_states(self, scenario, context: dict[str, Any]) -> np.ndarray:
        return np.zeros(self.n_states(scenario))

    def check(self, scenario, parts: dict[str, Part]) -> None:
        """Raise ``ValueError`` (naming the keys and the allowed range) if this part cannot be
        built for ``scenario``. Called at validation for every part the scenario selects, with
        ``parts`` (stage -> part) the selected parts, whose capabilities it may query. The
        default runs :meth:`check_scenario`."""
        self.check_scenario(scenario)

    def check_scenario(self, scenario) -> None:
        """The checks of this part that need only the scenario (see :meth:`check`)."""

    def memory(self, scenario) -> int:
        """Bytes this part's parameters hold for a run of ``scenario`` beyond a few kB (e.g.
        pre-generated noise), for the memory check before the run; ``memory_keys`` names the
        keys that bound them."""
        return 0

    def series(self, params, times: np.ndarray) -> dict[str, tuple]:
        """Quantities of this part computed after the run from its parameters, for the dataset:
        name -> (dims, values, attrs); at the log ``times`` (T,) (e.g. the wind) or of the run
        (e.g. the sensors' biases)."""
        return {}

    @property
    def diagnostic_width(self) -> int:
        return sum(d.width for d in self.diagnostics)

    @property
    def is_cacheable(self) -> bool:
        if self.cacheable is not None:
            return self.cacheable
        module = type(self).__module__
        return module.startswith("quadpayload.") or from_plugin(module)


def params_by_name(part: Part, scenario):
    """``part.params_type`` with each field read from ``scenario`` by its name: a key of the
    part's own section (``kp``: ``scenario.controller.kp`` for a controller), else
    ``<section>_<key>`` of another section (``quadrotor_mass``: ``scenario.quadrotor.mass``,
    ``formation_n``: ``scenario.formation.n``). :class:`PartError` names a field that is
    neither."""
    own = getattr(scenario, part.stage, None)
    values = []
    for name in part.params_type._fields:
        if own is not None and name in type(own).model_fields:
            values.append(getattr(own, name))
            continue
        section, _, key = name.partition("_")
        other = getattr(scenario, section, None) if key else None
        if other is None or key not in type(other).model_fields:
            raise PartError(f"{_name(type(part))}: its params field {name!r} is neither a key "
                            f"of its {part.stage} section nor <section>_<key> of the scenario "
                            f"(e.g. quadrotor_mass); name it so, or give the part a params() "
                            f"of its own")
        values.append(getattr(other, key))
    return part.params_type(*values)


def _required(method):
    """Marks a stage's kernel method that every concrete part must provide."""
    method.required = True
    return method


class Reference(Part):
    """Desired states: ``reference_kernel()(p, t, out)`` fills ``out`` (N + 1, NREF) (layout
    ``R_*``): rows 0..N-1 every quad's, row N the payload's on a plant with a payload (and where
    the payload would be when ``context["payload_row"]`` asks for it, as
    ``core.reference.payload_references`` does for the dataset). Every consumer of a desired
    state reads it there: the controllers, the log, the dataset."""

    stage = "reference"
    kernels = {"reference_kernel": ("p", "t", "out")}

    @_required
    def reference_kernel(self):
        raise NotImplementedError


class Sensors(Part):
    """What the controller sees: ``sense_kernel()(p, t, y, trig, work, meas, meas_trig)``.

    ``y`` is the closed-loop state, ``trig`` the plant's attitude trig rows of it; the kernel
    writes the measured plant state (n_plant,) into ``meas`` and its attitude trig into
    ``meas_trig``. ``meas`` holds 3 N values after the plant state: a part that measures the
    neighbours' relative positions (``measures_neighbours``) writes there each quad's measured
    mean offset of its neighbours (core/sensors.py, ``neighbour_block``). The kernel may keep
    state in its work between calls (a held measurement, a filter); the engine calls it in time
    order. ``diagnostics_kernel()(p, t, meas, meas_trig, work, out)`` fills ``out`` (N,
    diagnostic_width) at a log row, right after ``sense`` at the same state: what the
    controller saw. A part with ``passthrough = True`` needs no kernel: the controller sees
    ``y`` and ``trig`` themselves.
    """

    stage = "sensors"
    kernels = {"sense_kernel": ("p", "t", "y", "trig", "work", "meas", "meas_trig"),
               "diagnostics_kernel": ("p", "t", "meas", "meas_trig", "work", "out")}
    passthrough_kernels = ("sense_kernel",)
    passthrough: ClassVar[bool] = False
    """Capability: the part hands the true state on unchanged (it takes no noise levels)."""
    measures_neighbours: ClassVar[bool] = False
    """Capability: the part can measure the neighbours' relative positions
    (``sensors.neighbours``) and write them after the plant state in ``meas``."""

    @_required
    def sense_kernel(self):
        if self.passthrough:
            return _unused_sense
        raise NotImplementedError

    def diagnostics_kernel(self):
        return _no_sensor_diagnostics


class Controller(Part):
    """Inputs u (N, 4) of every quad from the measured state.

    ``control_kernel(plant)(p, t, meas, trig, ref, z, work, plant_p, plant_work, u, z_rate)``:
    ``z`` the controller's own states (a slice of the closed-loop state), ``z_rate`` their time
    derivative (written), ``ref`` the reference rows. ``diagnostics_kernel(plant)(p, t, meas,
    trig, ref, z, work, plant_p, plant_work, u, out)`` fills ``out`` (N, diagnostic_width) right
    after a control evaluation at the same state, with the plant's forces under the applied
    inputs ``u`` in ``plant_work``. A controller that needs the true plant (known dynamics) gets
    its part, ``plant``, to specialise on.
    """

    stage = "controller"
    kernels = {"control_kernel": ("p", "t", "meas", "trig", "ref", "z", "work", "plant_p",
                                  "plant_work", "u", "z_rate"),
               "diagnostics_kernel": ("p", "t", "meas", "trig", "ref", "z", "work", "plant_p",
                                      "plant_work", "u", "out")}
    kernel_args = ("plant",)
    reads_plant: ClassVar[bool] = True
    """Capability: the kernels read the plant's bundles (``plant_p``, ``plant_work``); a
    controller whose kernels do not gets empty tuples in their place, so that its kernels
    compile once for every plant."""

    @_required
    def control_kernel(self, plant: Plant):
        raise NotImplementedError

    def diagnostics_kernel(self, plant: Plant):
        return _no_controller_diagnostics

    def check(self, scenario, parts: dict[str, Part]) -> None:
        """The scenario's checks (:meth:`check_scenario`), then :meth:`check_plant` with the
        selected plant."""
        self.check_scenario(scenario)
        self.check_plant(parts["plant"])

    def check_scenario(self, scenario) -> None:
        """The section's ``check_scenario`` (checks across sections: gains that depend on the
        plant and the leader)."""
        self.section.check_scenario(scenario)

    def check_plant(self, plant: Plant) -> None:
        """Raise ``ValueError`` (naming the keys) if this controller cannot run on ``plant``."""


class Actuators(Part):
    """Applied inputs from commanded ones, with states of their own (rotor forces, lags).

    ``actuate_kernel()(p, t, u_cmd, x, work, u, x_rate)``: ``u_cmd`` (N, 4) the commanded
    inputs, ``x`` the part's own states (``n_states`` of them, the slice of the closed-loop state
    after the controller's); writes the applied inputs (N, 4) into ``u`` and the states' time
    derivative into ``x_rate``. The engine calls it at every integrator stage in both control
    modes: a sampled controller holds its command, never the actuators' rates, for actuators
    are physics, not software. ``diagnostics_kernel()(p, t, u_cmd, x, work, u, out)`` fills
    ``out`` (N, diagnostic_width) at a log row, right after ``actuate`` at the same state.
    With ``passthrough = True`` (no states, no diagnostics) the plant gets ``u_cmd`` itself.
    """

    stage = "actuators"
    kernels = {"actuate_kernel": ("p", "t", "u_cmd", "x", "work", "u", "x_rate"),
               "diagnostics_kernel": ("p", "t", "u_cmd", "x", "work", "u", "out")}
    passthrough_kernels = ("actuate_kernel",)
    passthrough: ClassVar[bool] = False
    """Capability: the plant gets the commanded inputs unchanged."""
    saturates: ClassVar[bool] = False
    """Capability: the applied inputs are bounded by a rotor force limit
    (:meth:`force_limit`)."""

    def force_limit(self, scenario) -> float:
        """Capability: the force limit of one rotor [N] in ``scenario``; ``inf`` for actuators
        that do not saturate."""
        return math.inf

    @_required
    def actuate_kernel(self):
        if self.passthrough:
            return _unused_actuate
        raise NotImplementedError

    def diagnostics_kernel(self):
        return _no_actuator_diagnostics


class Plant(Part):
    """The physical system: N quadrotors (12 states each, layout.py) and what couples them.

    Every plant's params have ``n`` (quads) and ``quad`` (the quadrotor parameters of
    plants/quadrotor.py) and ``has_payload``; its work has ``trig`` (N, 8) and ``fext`` (N, 3),
    the external force on each quad [N, world frame]. Kernels:
    ``prepare_kernel()(p, y, work)`` (attitude trig of y), ``forces_kernel()(p, t, y, u, work)``
    (fext and any internal forces), ``derivative_kernel()(p, env, t, y, u, work, dy)`` (the plant
    states' rates, environment forces included) and ``diagnostics_kernel()(p, y, u, work, out)``
    (after ``forces``).
    """

    stage = "plant"
    kernels = {"prepare_kernel": ("p", "y", "work"),
               "forces_kernel": ("p", "t", "y", "u", "work"),
               "derivative_kernel": ("p", "env", "t", "y", "u", "work", "dy"),
               "diagnostics_kernel": ("p", "y", "u", "work", "out")}
    has_payload: ClassVar[bool] = False
    """Capability: the plant carries a payload, whose states follow the quads'."""
    rigid_payload: ClassVar[bool] = False
    """Capability: the payload is a rigid body: its unit quaternion and body angular velocity
    (layout ``P_QUAT``, ``P_OMEGA``) follow its position and velocity, and its params have
    ``attach`` (N, 3), the cables' attachment points in the body frame [m]."""
    forces_depend_on_inputs: ClassVar[bool] = False
    """Capability: the forces on the quads depend on the inputs, not on the state alone (an
    algebraic loop for a controller that uses them; nothing a load cell could measure)."""

    def dense_input_coupling(self, scenario) -> bool:
        """Capability: the forces on each quad depend on other quads' inputs of other channels,
        so a controller that solves the algebraic loop solves one dense system (P1's printed
        force mapping, R5)."""
        return False

    def cable_anchors(self, scenario):
        """Capability: the cables' ends on the payload at its design attitude, (N, 3) [m, world
        frame, from its centre of mass], about which the formation is placed; None: every
        cable ends at the payload's centre (a point mass, or no payload)."""
        return None

    def hover_thrust(self, scenario) -> float:
        """Each quad's share of the hover load [N] (the thrust that holds the formation at its
        design equilibrium): the quad's weight and, with a payload, 1/N of the payload's."""
        q = scenario.quadrotor
        share = scenario.payload.mass * q.gravity / scenario.formation.n
        return q.mass * q.gravity + (share if self.has_payload else 0.0)

    @_required
    def prepare_kernel(self):
        raise NotImplementedError

    @_required
    def forces_kernel(self):
        raise NotImplementedError

    @_required
    def derivative_kernel(self):
        raise NotImplementedError

    def diagnostics_kernel(self):
        return _no_plant_diagnostics


class Environment(Part):
    """Forces from the surroundings: ``forces_kernel()(p, t, y, fext, payload_force)`` adds
    to the plant's external forces on the quads (N, 3) and on the payload (3,)."""

    stage = "environment"
    kernels = {"forces_kernel": ("p", "t", "y", "fext", "payload_force")}

    @_required
    def forces_kernel(self):
        raise NotImplementedError


def _signature(stage_cls: type, method: str) -> str:
    return f"{method}({', '.join(stage_cls.kernel_args)}) -> kernel" \
           f"({', '.join(stage_cls.kernels[method])})"


def _check_declaration(cls) -> None:
    """The checks of a concrete part's class statement (:class:`PartError`, naming it)."""
    name = _name(cls)
    stage_cls = next((c for c in cls.__mro__ if "kernels" in c.__dict__ and c is not Part), None)
    if cls.stage not in STAGES or stage_cls is None:
        raise PartError(f"{name}: a part subclasses one of the stage classes of "
                        f"quadpayload.core.stages ({', '.join(STAGES)})")
    if not (isinstance(cls.params_type, type) and issubclass(cls.params_type, tuple)
            and cls.params_type is not tuple):
        raise PartError(f"{name}: params_type must be a namedtuple class of the part's own "
                        f"(numba dispatches on it); got {cls.params_type!r}")
    if cls.diagnostics and "diagnostics_kernel" not in cls.kernels:
        raise PartError(f"{name}: declares diagnostics, but {cls.stage} parts log none")
    for method in cls.kernels:
        given = cls.__dict__.get(method)
        if given is not None and hasattr(given, "py_func"):
            # the kernel itself in place of a method: the part's kernel for every other part
            setattr(cls, method, lambda self, *args, _kernel=given: _kernel)
        if getattr(cls, method) is not getattr(stage_cls, method):
            continue  # the part's own
        if method == "diagnostics_kernel" and cls.diagnostics:
            logged = ", ".join(d.name for d in cls.diagnostics)
            raise PartError(f"{name}: declares diagnostics ({logged}) but no "
                            f"diagnostics_kernel() to fill them; provide "
                            f"{_signature(stage_cls, method)}")
        if getattr(getattr(stage_cls, method), "required", False) and not (
                cls.passthrough and method in cls.passthrough_kernels):
            raise PartError(f"{name}: no {method}(); a {cls.stage} part provides "
                            f"{_signature(stage_cls, method)}")
    section = cls.section
    if cls.stage != "controller":
        base = STAGE_BASES[cls.stage]
        if section is not None and not (isinstance(section, type) and issubclass(section, base)):
            raise PartError(f"{name}: its section must be a subclass of "
                            f"quadpayload.config.parts.{base.__name__}, or None; got "
                            f"{section!r}")
    else:
        if not (isinstance(section, type) and issubclass(section, ControllerSection)):
            raise PartError(f"{name}: its section must subclass "
                            f"quadpayload.config.parts.ControllerSection; got {section!r}")
        field = section.model_fields.get("kind")
        if field is None or field.default != cls.kind:
            raise PartError(f"{name}: its section {section.__qualname__} must have "
                            f"kind: Literal[{cls.kind!r}] = {cls.kind!r} (its default is "
                            f"{None if field is None else field.default!r})")


def _positional(fn) -> tuple[int, int | None]:
    """(required, most) positional parameters of ``fn`` (``None``: any number)."""
    params = inspect.signature(getattr(fn, "py_func", fn)).parameters.values()
    if any(p.kind is p.VAR_POSITIONAL for p in params):
        return 0, None
    positional = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    required = [p for p in positional if p.default is p.empty]
    return len(required), len(positional)


def _check_kernels(part: Part, *args) -> None:
    """The part's kernels, from its kernel methods called with ``args``, take the positional
    parameters its stage declares (:class:`PartError` naming the part)."""
    cls = type(part)
    for method, expected in cls.kernels.items():
        if part.passthrough and method in cls.passthrough_kernels:
            continue
        try:
            fn = getattr(part, method)(*args)
        except ValueError:
            continue  # a combination the part refuses (check_plant): never compiled
        check_kernel(_name(cls), method, fn, expected, f"a {part.stage} kernel")


def check_kernel(owner: str, method: str, fn, expected: tuple[str, ...], what: str) -> None:
    """Refuse (:class:`PartError`, naming ``owner``) a kernel ``fn``, returned by ``method``,
    that is not callable with the positional parameters ``expected`` (checked on the Python
    function of a compiled kernel, its ``py_func``)."""
    if not callable(fn):
        raise PartError(f"{owner}: {method}() returned {fn!r}, not a kernel")
    low, high = _positional(fn)
    n = len(expected)
    if n < low or (high is not None and n > high):
        got = getattr(fn, "py_func", fn)
        raise PartError(f"{owner}: {method}() returns {got.__qualname__}{inspect.signature(got)}, "
                        f"which does not take the {n} positional parameters of {what} "
                        f"({', '.join(expected)})")


def _check_pairs(part: Part) -> None:
    """The kernels of a part whose kernel methods take other parts (a controller takes the
    plant), checked against every registered part they may be given."""
    if part.stage == "controller":
        for plant in registry.registered("plant").values():
            _check_kernels(part, plant)
    elif part.stage == "plant":
        for controller in registry.registered("controller").values():
            _check_kernels(controller, part)


def register(part: Part) -> Part:
    """Register a part under its stage and kind (a later registration of the same kind replaces
    the earlier one). Returns the part, so a module can write ``PART = register(MyPart())``.
    Refuses (:class:`PartError`) a part whose bundle type another registered part owns, or
    whose kernels do not take the positional parameters of its stage."""
    if not isinstance(part, Part):
        raise PartError(f"register: {part!r} is not a part (an instance of a stage class)")
    owner = registry.owner_of(part.params_type)
    if owner is not None and (owner.stage, owner.kind) != (part.stage, part.kind):
        raise PartError(f"{_name(type(part))}: its bundle type {part.params_type.__qualname__} "
                        f"is already the bundle of {_name(type(owner))}; every part declares "
                        f"a namedtuple class of its own")
    if not part.kernel_args:
        _check_kernels(part)
    old = registry.registered(part.stage).get(part.kind)
    registry.add(part)
    try:
        _check_pairs(part)
    except PartError:  # refused: the registry as it was
        registry.remove(part.stage, part.kind)
        if old is not None:
            registry.add(old)
        raise
    return part


def unregister(stage: str, kind: str) -> Part:
    """Take the part ``kind`` of ``stage`` out of the registry (the engine's and the
    configuration's: a scenario that selects it is then refused); returns it."""
    try:
        return registry.remove(stage, kind)
    except KeyError:
        raise KeyError(f"no {stage} part named {kind!r} is registered") from None


def get(stage: str, kind: str) -> Part:
    """The registered part of ``stage`` named ``kind``."""
    return registry.lookup(stage, kind)


def kinds(stage: str) -> tuple[str, ...]:
    """Kinds registered for ``stage``, in registration order."""
    return registry.kinds(stage)


def part_of(params) -> Part:
    """The part whose parameter bundle ``params`` is (Python path)."""
    part = registry.owner_of(type(params))
    if part is None:
        raise KeyError(f"no registered part has the bundle type {type(params).__qualname__}")
    return part


def _part_of_type(numba_type) -> Part:
    part = registry.owner_of(numba_type.instance_class)
    if part is None:
        raise KeyError(f"no registered part has the bundle type {numba_type}")
    return part


@kernel(forceinline=True)
def _unused_sense(p, t, y, trig, work, meas, meas_trig):
    """Never called: the engine hands a pass-through part's input on itself."""


@kernel(forceinline=True)
def _no_sensor_diagnostics(p, t, meas, meas_trig, work, out):
    """A sensors part that logs nothing."""


@kernel(forceinline=True)
def _unused_actuate(p, t, u_cmd, x, work, u, x_rate):
    """Never called: the engine hands a pass-through part's input on itself."""


@kernel(forceinline=True)
def _no_actuator_diagnostics(p, t, u_cmd, x, work, u, out):
    """An actuators part that logs nothing."""


@kernel(forceinline=True)
def _no_controller_diagnostics(p, t, meas, trig, ref, z, work, plant_p, plant_work, u, out):
    """A controller that logs nothing."""


@kernel(forceinline=True)
def _no_plant_diagnostics(p, y, u, work, out):
    """A plant that logs nothing."""
