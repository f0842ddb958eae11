"""Scenario schema: every parameter of a run, validated before anything is simulated.

Defaults are the paper's section 4 (errata, parameters). Units are SI: every physical quantity
is declared with :func:`~quadpayload.config.fields.quantity`, which keeps its unit beside
its description (``quadpayload keys`` and docs/keys.md list both, with the ranges read from the
constraints). Unknown keys are refused; every bound that a simulation relies on is checked
here, so a bad value fails with the field's dotted name and the allowed range instead of deep
inside a kernel. The leader's trajectories are each declared with their compiled function in
:mod:`quadpayload.core.trajectories`, selected by :mod:`quadpayload.config.leader`.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import (
    Field,
    model_validator,
)

from quadpayload.config import registry
from quadpayload.config.faults import Fault
from quadpayload.config.fields import (
    Angle,
    Integer,
    NonNegFloat,
    Number,
    PositiveFloat,
    Section,
    Vec3,
    quantity,
)
from quadpayload.config.leader import Leader, default_leader
from quadpayload.config.parts import (
    ActuatorsSection,
    ControllerConfig,
    EnvironmentSection,
    PlantSection,
    ReferenceSection,
    SensorsSection,
    _default_controller,
    stage_field,
)
from quadpayload.config.presets import apply_quadrotor_preset


class QuadrotorParams(Section):
    """Rigid-body and rotor parameters of one quadrotor (eq. 1, eq. 2; paper section 4, or the
    values of ``preset``, which keys given explicitly override)."""

    preset: Literal["paper", "generic-1kg"] = Field(
        "paper", description="paper: section 4 (inertia about 100x a 1 kg frame's, d/b = "
                             "0.4 m); generic-1kg: PX4's simulated 1 kg quad (docs/model.md); "
                             "the quadrotor keys given override it")
    mass: PositiveFloat = quantity(1.1, "kg", "m, the mass of one quad")
    gravity: PositiveFloat = quantity(9.8, "m/s^2", "g, the gravitational acceleration")
    rotor_inertia: NonNegFloat = quantity(0.2, "N s^2/rad", "J_r, the rotor inertia of eq. 1")
    arm_length: PositiveFloat = quantity(0.21, "m", "l, from the centre to a rotor")
    ix: PositiveFloat = quantity(1.22, "N s^2/rad", "I_x, the moment of inertia about x")
    iy: PositiveFloat = quantity(1.22, "N s^2/rad", "I_y, the moment of inertia about y")
    iz: PositiveFloat = quantity(2.22, "N s^2/rad", "I_z, the moment of inertia about z")
    drag_translational: tuple[NonNegFloat, NonNegFloat, NonNegFloat] = quantity(
        (0.1, 0.1, 0.1), "N s/m", "K1, K2, K3: translational drag along x, y, z")
    drag_rotational: tuple[NonNegFloat, NonNegFloat, NonNegFloat] = quantity(
        (0.12, 0.12, 0.12), "N s/rad", "K4, K5 (times l in eq. 1), K6: rotational drag")
    lift_coefficient: PositiveFloat = quantity(5.0, "N s^2", "b of eq. 2: rotor force b w^2")
    moment_factor: PositiveFloat = quantity(2.0, "N m s^2",
                                            "d of eq. 2: rotor drag torque d w^2")

    @model_validator(mode="before")
    @classmethod
    def _preset(cls, data):
        return apply_quadrotor_preset(data)


class NominalParams(Section):
    """The controller's nominal model where it differs from the plant (parameter mismatch).

    Any field left out takes the plant's value. Used by the SMC with unknown dynamics (its
    nominal f and g) and the NSMC (its input gains g); the known-dynamics SMC uses the truth.
    """

    mass: PositiveFloat | None = quantity(None, "kg", "nominal m (null: the plant's)")
    rotor_inertia: NonNegFloat | None = quantity(None, "N s^2/rad",
                                                 "nominal J_r (null: the plant's)")
    arm_length: PositiveFloat | None = quantity(None, "m", "nominal l (null: the plant's)")
    ix: PositiveFloat | None = quantity(None, "N s^2/rad", "nominal I_x (null: the plant's)")
    iy: PositiveFloat | None = quantity(None, "N s^2/rad", "nominal I_y (null: the plant's)")
    iz: PositiveFloat | None = quantity(None, "N s^2/rad", "nominal I_z (null: the plant's)")
    drag_translational: tuple[NonNegFloat, NonNegFloat, NonNegFloat] | None = quantity(
        None, "N s/m", "nominal K1, K2, K3 (null: the plant's)")
    drag_rotational: tuple[NonNegFloat, NonNegFloat, NonNegFloat] | None = quantity(
        None, "N s/rad", "nominal K4, K5, K6 (null: the plant's)")


class PayloadParams(Section):
    mass: PositiveFloat = quantity(0.5, "kg", "m_L, the payload's mass")
    drag: NonNegFloat = quantity(0.05, "N s/m", "linear air drag on the payload (P2)")


class CableParams(Section):
    length: PositiveFloat = quantity(4.0, "m", "L, below the 1 km position limit of a run",
                                     lt=1000.0)
    stiffness: PositiveFloat = quantity(2000.0, "N/m", "k_c, of each cable (P2)")
    damping: NonNegFloat = quantity(20.0, "N s/m", "c_c, of each cable (P2)")


class GroundParams(Section):
    """Ground contact of the payload at z = 0 (P2 only; the quads have none)."""

    enabled: bool = Field(True, description="the payload meets the ground at z = 0 (P2)")
    stiffness: PositiveFloat = quantity(5000.0, "N/m", "ground contact stiffness (P2)")
    damping: NonNegFloat = quantity(100.0, "N s/m", "ground contact damping (P2)")
    friction: NonNegFloat = quantity(2.0, "N s/m", "viscous friction while in contact (P2)")


class FormationParams(Section):
    n: Integer = Field(3, ge=2, description="number of quads N")
    alpha: Number = quantity(math.pi / 6, "rad", "design cable angle alpha^d from the vertical",
                             gt=0.0, lt=math.pi / 2)
    beta_leader: Angle = quantity(math.pi / 2, "rad", "leader azimuth beta_L^d")


class SimConfig(Section):
    t_final: PositiveFloat = quantity(120.0, "s", "duration of the run")
    dt: PositiveFloat = quantity(0.001, "s", "integrator step (RK4)")
    integrator: Literal["rk4", "rk45"] = Field(
        "rk4", description="fixed-step RK4, or adaptive RK45 for reference runs of smooth "
                           "controllers (max_step, rtol, atol)")
    control: Literal["continuous", "sampled"] = Field(
        "continuous", description="controller in every stage, or zero-order hold at control_rate")
    control_rate: PositiveFloat = quantity(1000.0, "Hz", "sampled control only")
    control_delay: NonNegFloat = quantity(
        0.0, "s", "transport delay from measurement to applied input, a whole number of "
                  "control periods (sampled control only; docs/conventions.md)")
    log_interval: PositiveFloat = quantity(0.01, "s", "logging step, a multiple of dt")
    seed: Integer = Field(0, ge=0, description="seeds the network's hidden weights H")
    max_step: PositiveFloat = quantity(0.01, "s", "RK45 step bound")
    rtol: PositiveFloat = quantity(1e-7, "1", "RK45 relative tolerance")
    atol: PositiveFloat = quantity(1e-9, "mixed", "RK45 absolute tolerance, in each state's "
                                                  "unit")

    @model_validator(mode="after")
    def _steps(self):
        ratio = self.t_final / self.dt
        if ratio < 1.0:
            raise ValueError(f"sim.dt ({self.dt} s) must not exceed sim.t_final ({self.t_final} s)")
        if abs(ratio - round(ratio)) > 1e-6 * ratio:
            raise ValueError(f"sim.t_final ({self.t_final} s) must be a whole number of "
                             f"sim.dt ({self.dt} s) steps")
        log = self.log_interval / self.dt
        if abs(log - round(log)) > 1e-6 * max(1.0, log) or round(log) < 1:
            raise ValueError(f"sim.log_interval ({self.log_interval} s) must be a whole multiple "
                             f"of sim.dt ({self.dt} s)")
        if self.control == "sampled":
            period = 1.0 / self.control_rate / self.dt
            if abs(period - round(period)) > 1e-6 * max(1.0, period) or round(period) < 1:
                raise ValueError(
                    f"sim.dt ({self.dt} s) must divide the control period 1/sim.control_rate "
                    f"({1.0 / self.control_rate} s) into whole steps")
            if self.integrator == "rk45":
                raise ValueError("sim.integrator: rk45 needs sim.control = continuous "
                                 "(a held input is a fixed-step notion)")
            periods = self.control_delay * self.control_rate
            if abs(periods - round(periods)) > 1e-6 * max(1.0, periods):
                raise ValueError(
                    f"sim.control_delay ({self.control_delay:g} s) must be a whole number of "
                    f"control periods 1/sim.control_rate ({1.0 / self.control_rate:g} s)")
        elif self.control_delay > 0.0:
            raise ValueError(f"sim.control_delay ({self.control_delay:g} s) needs sim.control = "
                             f"sampled; under continuous control it must be 0")
        return self

    @property
    def n_steps(self) -> int:
        return int(round(self.t_final / self.dt))

    @property
    def log_every(self) -> int:
        return int(round(self.log_interval / self.dt))

    @property
    def sample_every(self) -> int:
        if self.control == "continuous":
            return 0
        return int(round(1.0 / self.control_rate / self.dt))

    @property
    def delay_samples(self) -> int:
        """The control delay in control periods (0 under continuous control)."""
        if self.control == "continuous":
            return 0
        return int(round(self.control_delay * self.control_rate))


class InitialState(Section):
    """Initial positions [m] (section 4 by default). ``null`` quad positions: at rest on the
    ground under the formation positions at t = 0; ``null`` payload position (P2): on the ground
    under the quads' centroid."""

    quad_positions: list[Vec3] | None = quantity(
        [(0.0, 5.0, 0.0), (-3.0, 3.5, 0.0), (2.0, 2.0, 0.0)], "m",
        "one position per quad (N of them); null: at rest on the ground under the formation "
        "positions at t = 0")
    quad_yaw: Angle = quantity(0.0, "rad", "initial yaw of every quad")
    payload_position: Vec3 | None = quantity(
        None, "m", "null: on the ground under the quads' centroid (P2)")
    payload_attitude: Vec3 | None = quantity(
        None, "rad", "rigid plant: the payload's ZYX Euler angles (roll, pitch, yaw); null: "
                     "level, yawed so that quad 1's attachment point lies at the leader's "
                     "azimuth formation.beta_leader")


class Scenario(Section):
    """A complete, validated run description."""

    name: str = Field("custom", description="shown in results and reports (a scenario file's "
                                            "default: its file name)")
    description: str = Field("", description="one line, shown by 'quadpayload scenarios'")
    quadrotor: QuadrotorParams = QuadrotorParams()
    payload: PayloadParams = PayloadParams()
    cable: CableParams = CableParams()
    ground: GroundParams = GroundParams()
    formation: FormationParams = FormationParams()
    leader: Leader = Field(default_factory=default_leader,
                           description="the leader's trajectory (core/trajectories); each kind "
                                       "has its own keys")
    reference: ReferenceSection = stage_field("reference", "the reference stage; a part's own "
                                                          "keys in its section")
    plant: PlantSection = stage_field("plant", "the plant; a part's own keys in its section")
    controller: ControllerConfig = Field(
        default_factory=_default_controller,
        description="a registered controller (docs/extending.md); each kind has its own keys; "
                    "those of another kind are refused, or dropped where inherited through "
                    "extends")
    sensors: SensorsSection = stage_field("sensors", "what the controller sees; a part's own "
                                                     "keys in its section")
    actuators: ActuatorsSection = stage_field("actuators", "from commanded to applied inputs; a "
                                                           "part's own keys in its section")
    environment: EnvironmentSection = stage_field("environment", "the surroundings' forces; a "
                                                                 "part's own keys in its section")
    faults: list[Fault] = Field(default_factory=list,
                                description="events that change the plant from a time on")
    sim: SimConfig = SimConfig()
    initial: InitialState = InitialState()

    @model_validator(mode="after")
    def _consistent(self):
        pos = self.initial.quad_positions
        if pos is not None and len(pos) != self.formation.n:
            raise ValueError(f"initial.quad_positions: {len(pos)} positions given for "
                             f"formation.n = {self.formation.n} quads (set it to null to start "
                             f"every quad on the ground under its formation position)")
        for k, fault in enumerate(self.faults):
            if fault.quad > self.formation.n:
                raise ValueError(f"faults.{k}.quad: {fault.quad} is not a quad of formation.n = "
                                 f"{self.formation.n} (allowed 1..{self.formation.n})")
        if self.sim.integrator == "rk45" and getattr(self.controller, "switching",
                                                      None) == "sign":
            raise ValueError("sim.integrator: rk45 cannot integrate controller.switching = sign "
                             "(its step collapses; errata, control modes); use rk4")
        return self


# the package's own parts and trajectories register now, before a module that defines one can
# be imported on its own: the kinds are listed (keys, messages) in the order they declare
registry.load_builtin()
