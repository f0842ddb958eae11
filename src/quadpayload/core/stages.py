"""The closed loop as a fixed pipeline of stages, and the contract every part of a stage keeps.

::

    reference -> sensors -> controller -> actuators -> plant (+ environment forces)

A *part* is one implementation of one stage (the ``nsmc`` controller, the ``cable`` plant, the
``ideal`` sensors). It is one module that defines a subclass of :class:`Part` and registers an
instance with :func:`register`. A part declares, in one place:

- ``section``: its configuration section (a pydantic model with its own keys; controllers only,
  the other stages are configured by the shared schema),
- ``params(scenario, context)``: its parameter bundle, a ``namedtuple`` whose *class is the
  part's own*: numba types a named tuple by its class, so every combination of parts is a
  distinct signature of the engine's integrator, compiled (and cached on disk) once,
- ``work(scenario, context)``: its scratch arrays, allocated once per run (a ``namedtuple`` too),
- ``n_states(scenario)`` and ``initial_states(...)``: its own states in the closed-loop state
  vector (plant, controller and actuators parts; see below),
- ``check_scenario(scenario)``: refuses, at validation, a scenario it cannot be built for,
- ``diagnostics``: the per-quad quantities it logs (:class:`Diagnostic`: name, width, units),
- its compiled functions (``kernel(forceinline=True)``: compiled and cached on their own,
  inlined by LLVM), returned by the ``*_kernel`` methods.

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

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from quadpayload.config.parts import register_controller_section, register_kind
from quadpayload.core.numerics import kernel
from quadpayload.core.plugins import from_plugin

STAGES = ("reference", "sensors", "controller", "actuators", "plant", "environment")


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


class Part:
    """Base of every stage part; see the module docstring for the contract."""

    stage: ClassVar[str] = ""
    kind: ClassVar[str] = ""
    params_type: ClassVar[type] = tuple
    label: ClassVar[str] = ""
    diagnostics: ClassVar[tuple[Diagnostic, ...]] = ()
    # the keys that bound memory(): named when a run would not fit
    memory_keys: ClassVar[tuple[str, ...]] = ("sim.t_final",)
    # parts outside the package and its plugins are compiled without the on-disk cache by
    # default: the cache index pickles the parameter types by module name, which may not be
    # importable later (a plugin's module is: its entry point names it)
    cacheable: ClassVar[bool | None] = None

    def params(self, scenario, context: dict[str, Any]):
        raise NotImplementedError

    def work(self, scenario, context: dict[str, Any]):
        return ()

    def n_states(self, scenario) -> int:
        return 0

    def initial_states(self, scenario, context: dict[str, Any]) -> np.ndarray:
        return np.zeros(self.n_states(scenario))

    def check_scenario(self, scenario) -> None:
        """Raise ``ValueError`` (naming the keys and the allowed range) if this part cannot be
        built for ``scenario``; called when a scenario that selects it is validated."""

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


class Reference(Part):
    """Desired states: ``reference_kernel()(p, t, out)`` fills ``out`` (N + 1, NREF) (layout
    ``R_*``): rows 0..N-1 every quad's, row N the payload's on a plant with a payload (and where
    the payload would be when ``context["payload_row"]`` asks for it, as
    ``core.reference.payload_references`` does for the dataset). Every consumer of a desired
    state reads it there: the controllers, the log, the dataset."""

    stage = "reference"

    def reference_kernel(self):
        raise NotImplementedError


class Sensors(Part):
    """What the controller sees: ``sense_kernel()(p, t, y, trig, work, meas, meas_trig)``.

    ``y`` is the closed-loop state, ``trig`` the plant's attitude trig rows of it; the kernel
    writes the measured plant state (n_plant,) into ``meas`` and its attitude trig into
    ``meas_trig``. ``meas`` holds 3 N values after the plant state: a part that measures the
    neighbours' relative positions writes there each quad's measured mean offset of its
    neighbours (core/sensors.py, ``neighbour_block``). The kernel may keep state in its
    work between calls (a held measurement, a filter); the engine calls it in time order.
    ``diagnostics_kernel()(p, t, meas, meas_trig, work, out)`` fills ``out`` (N,
    diagnostic_width) at a log row, right after ``sense`` at the same state: what the
    controller saw. A part with ``passthrough = True`` needs no kernel: the controller sees
    ``y`` and ``trig`` themselves.
    """

    stage = "sensors"
    passthrough: ClassVar[bool] = False

    def sense_kernel(self):
        if self.passthrough:
            return _unused_sense
        raise NotImplementedError

    def diagnostics_kernel(self):
        if not self.diagnostics:
            return _no_sensor_diagnostics
        raise NotImplementedError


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
    section: ClassVar[type] = object

    def control_kernel(self, plant: Plant):
        raise NotImplementedError

    def diagnostics_kernel(self, plant: Plant):
        raise NotImplementedError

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
    passthrough: ClassVar[bool] = False

    def actuate_kernel(self):
        if self.passthrough:
            return _unused_actuate
        raise NotImplementedError

    def diagnostics_kernel(self):
        if not self.diagnostics:
            return _no_actuator_diagnostics
        raise NotImplementedError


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
    has_payload: ClassVar[bool] = False
    forces_depend_on_inputs: ClassVar[bool] = False

    def hover_thrust(self, scenario) -> float:
        """Each quad's share of the hover load [N] (the thrust that holds the formation at its
        design equilibrium): the quad's weight and, with a payload, 1/N of the payload's."""
        q = scenario.quadrotor
        share = scenario.payload.mass * q.gravity / scenario.formation.n
        return q.mass * q.gravity + (share if self.has_payload else 0.0)

    def prepare_kernel(self):
        raise NotImplementedError

    def forces_kernel(self):
        raise NotImplementedError

    def derivative_kernel(self):
        raise NotImplementedError

    def diagnostics_kernel(self):
        raise NotImplementedError


class Environment(Part):
    """Forces from the surroundings: ``forces_kernel()(p, t, y, fext, payload_force)`` adds
    to the plant's external forces on the quads (N, 3) and on the payload (3,)."""

    stage = "environment"

    def forces_kernel(self):
        raise NotImplementedError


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


_PARTS: dict[str, dict[str, Part]] = {stage: {} for stage in STAGES}
_BY_TYPE: dict[type, Part] = {}


def register(part: Part) -> Part:
    """Register a part under its stage and kind (a later registration of the same kind replaces
    the earlier one). Returns the part, so a module can write ``PART = register(MyPart())``."""
    if part.stage not in _PARTS:
        raise ValueError(f"unknown stage {part.stage!r}; stages: {', '.join(STAGES)}")
    if not part.kind:
        raise ValueError(f"{type(part).__name__}: a part needs a kind")
    old = _PARTS[part.stage].get(part.kind)
    if old is not None:
        _BY_TYPE.pop(old.params_type, None)
    _PARTS[part.stage][part.kind] = part
    _BY_TYPE[part.params_type] = part
    register_kind(part.stage, part.kind, part.check_scenario)
    if part.stage == "controller":
        register_controller_section(part.kind, part.section)
    return part


def _builtin() -> None:
    from quadpayload.core import builtin  # noqa: F401  (registers the package's parts)


def get(stage: str, kind: str) -> Part:
    """The registered part of ``stage`` named ``kind``."""
    _builtin()
    try:
        return _PARTS[stage][kind]
    except KeyError:
        known = ", ".join(sorted(_PARTS.get(stage, {})))
        raise KeyError(f"no {stage} part named {kind!r}; registered: {known}") from None


def kinds(stage: str) -> tuple[str, ...]:
    """Kinds registered for ``stage``, in registration order."""
    _builtin()
    return tuple(_PARTS[stage])


def part_of(params) -> Part:
    """The part whose parameter bundle ``params`` is (Python path)."""
    return _BY_TYPE[type(params)]


def _part_of_type(numba_type) -> Part:
    return _BY_TYPE[numba_type.instance_class]
