"""Scenario schema: every parameter of a run, validated before anything is simulated.

Defaults are the paper's section 4 (SPEC §1). Units are SI and given on every field. Unknown keys
are refused; every bound that a simulation relies on is checked here, so a bad value fails with
the field's dotted name and the allowed range instead of deep inside a kernel.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal, Union

from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    field_validator,
    model_validator,
)

PositiveFloat = Annotated[float, Field(gt=0.0)]
NonNegFloat = Annotated[float, Field(ge=0.0)]
Vec3 = tuple[float, float, float]


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class QuadrotorParams(Section):
    """Rigid-body and rotor parameters of one quadrotor (eq. 1, eq. 2; paper section 4)."""

    mass: PositiveFloat = Field(1.1, description="m [kg]")
    gravity: PositiveFloat = Field(9.8, description="g [m/s^2]")
    rotor_inertia: NonNegFloat = Field(0.2, description="J_r [N s^2/rad]")
    arm_length: PositiveFloat = Field(0.21, description="l [m]")
    ix: PositiveFloat = Field(1.22, description="I_x [N s^2/rad]")
    iy: PositiveFloat = Field(1.22, description="I_y [N s^2/rad]")
    iz: PositiveFloat = Field(2.22, description="I_z [N s^2/rad]")
    drag_translational: tuple[NonNegFloat, NonNegFloat, NonNegFloat] = Field(
        (0.1, 0.1, 0.1), description="K1, K2, K3 [N s/m]")
    drag_rotational: tuple[NonNegFloat, NonNegFloat, NonNegFloat] = Field(
        (0.12, 0.12, 0.12), description="K4, K5 (times l in eq. 1), K6 [N s/rad]")
    lift_coefficient: PositiveFloat = Field(5.0, description="b [N s^2]")
    moment_factor: PositiveFloat = Field(2.0, description="d, eq. 2")


class NominalParams(Section):
    """The controller's nominal model where it differs from the plant (parameter mismatch).

    Any field left out takes the plant's value. Used by the SMC with unknown dynamics (its
    nominal f and g) and the NSMC (its input gains g); the known-dynamics SMC uses the truth.
    """

    mass: PositiveFloat | None = None
    rotor_inertia: NonNegFloat | None = None
    arm_length: PositiveFloat | None = None
    ix: PositiveFloat | None = None
    iy: PositiveFloat | None = None
    iz: PositiveFloat | None = None
    drag_translational: tuple[NonNegFloat, NonNegFloat, NonNegFloat] | None = None
    drag_rotational: tuple[NonNegFloat, NonNegFloat, NonNegFloat] | None = None


class PayloadParams(Section):
    mass: PositiveFloat = Field(0.5, description="m_L [kg]")
    drag: NonNegFloat = Field(0.05, description="linear air drag on the payload [N s/m] (P2)")


class CableParams(Section):
    length: PositiveFloat = Field(4.0, description="L [m]")
    stiffness: PositiveFloat = Field(2000.0, description="k_c [N/m] (P2)")
    damping: NonNegFloat = Field(20.0, description="c_c [N s/m] (P2)")


class GroundParams(Section):
    """Ground contact of the payload at z = 0 (P2 only; the quads have none)."""

    enabled: bool = True
    stiffness: PositiveFloat = Field(5000.0, description="[N/m]")
    damping: NonNegFloat = Field(100.0, description="[N s/m]")
    friction: NonNegFloat = Field(2.0, description="viscous friction while in contact [N s/m]")


class FormationParams(Section):
    n: int = Field(3, ge=2, description="number of quads N")
    alpha: float = Field(math.pi / 6, gt=0.0, lt=math.pi / 2,
                         description="design cable angle alpha^d from the vertical [rad]")
    beta_leader: float = Field(math.pi / 2, description="leader azimuth beta_L^d [rad]")


class _Yaw(Section):
    yaw: float = Field(0.5, description="desired yaw psi_d at t = 0 [rad]")
    yaw_rate: float = Field(0.0, description="[rad/s]")


class RampLeader(_Yaw):
    """The paper's leader: x = x0 + vx t, y = y0 + vy t, z = z0 + vz t."""

    kind: Literal["ramp"] = "ramp"
    start: Vec3 = Field((0.0, 0.0, 8.0), description="[m]")
    velocity: Vec3 = Field((1.0, 1.0, 0.0), description="[m/s]")


class HoverLeader(_Yaw):
    kind: Literal["hover"]
    position: Vec3 = Field((0.0, 0.0, 8.0), description="[m]")


class CircleLeader(_Yaw):
    kind: Literal["circle"]
    center: tuple[float, float] = Field((0.0, 0.0), description="[m]")
    altitude: float = Field(8.0, description="[m]")
    radius: PositiveFloat = Field(5.0, description="[m]")
    angular_rate: float = Field(0.2, description="[rad/s]")
    phase: float = Field(0.0, description="[rad]")


class Waypoint(Section):
    t: NonNegFloat = Field(description="arrival time [s]")
    position: Vec3 = Field(description="[m]")
    yaw: float = Field(0.5, description="[rad]")


class WaypointsLeader(Section):
    """Minimum-jerk segments between waypoints (rest at each one), held after the last."""

    kind: Literal["waypoints"]
    points: list[Waypoint] = Field(min_length=1)

    @field_validator("points")
    @classmethod
    def _increasing(cls, points):
        times = [p.t for p in points]
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ValueError(f"waypoint times must increase strictly, got {times}")
        return points


def _leader_kind(value) -> str | None:
    # a leader mapping without ``kind`` is the default ramp leader, so that e.g.
    # ``--set leader.velocity=[1, 0, 0]`` works on a scenario that names no leader
    if isinstance(value, dict):
        return value.get("kind", "ramp")
    return getattr(value, "kind", None)


Leader = Annotated[Union[Annotated[RampLeader, Tag("ramp")], Annotated[HoverLeader, Tag("hover")],
                         Annotated[CircleLeader, Tag("circle")],
                         Annotated[WaypointsLeader, Tag("waypoints")]],
                   Discriminator(_leader_kind)]


class PlantConfig(Section):
    model: Literal["paper", "cable"] = Field(
        "paper", description="paper: P1, eq. 8; cable: P2, the physical cable plant")
    y_sign: Literal["rotation", "paper"] = Field(
        "rotation", description="R2: s_y = -1 (ZYX rotation) or +1 (printed)")
    omega_r: Literal["zero", "rotors"] = Field("zero", description="R3")
    force_mapping: Literal["channel", "literal"] = Field("channel", description="R5 (P1)")


EtaLike = PositiveFloat | tuple[PositiveFloat, PositiveFloat, PositiveFloat, PositiveFloat]
EpsLike = NonNegFloat | tuple[NonNegFloat, NonNegFloat, NonNegFloat, NonNegFloat]
GAIN_PROFILES = {"default": 5.0, "paper-magnitudes": 50.0}


class InputScale(Section):
    """Scales that bring the network inputs to O(1) (R12)."""

    position: PositiveFloat = Field(5.0, description="[m]")
    velocity: PositiveFloat = Field(2.0, description="[m/s]")
    angle: PositiveFloat = Field(0.5, description="[rad]")
    rate: PositiveFloat = Field(1.0, description="[rad/s]")


class SurfaceGains(Section):
    """Overrides of the surface coefficients of eq. 13 (left out: a11 = a12 = a41 = a42 = 2 as
    in section 4; a21..a24, a31..a34 from lambda by SPEC R8)."""

    a11: float | None = None
    a12: float | None = None
    a21: float | None = None
    a22: float | None = None
    a23: float | None = None
    a24: float | None = None
    a31: float | None = None
    a32: float | None = None
    a33: float | None = None
    a34: float | None = None
    a41: float | None = None
    a42: float | None = None


class ControllerConfig(Section):
    kind: Literal["smc_known", "smc_unknown", "nsmc", "none"] = "smc_known"
    gains: Literal["default", "paper-magnitudes"] = Field(
        "default", description="R9: eta = eps = 5 (default) or 50 (paper-magnitudes)")
    eta: EtaLike | None = Field(None, description="eta_1..4, overrides the profile")
    epsilon: EpsLike | None = Field(None, description="eps_1..4 (SMC unknown), overrides")
    switching: Literal["sign", "sat", "tanh"] = "sat"
    kappa: PositiveFloat = Field(0.5, description="boundary layer of sat / tanh, eq. 37")
    lambda_: PositiveFloat = Field(0.7, alias="lambda", description="R8 triple-pole location")
    surfaces: SurfaceGains = SurfaceGains()
    pairing: Literal["standard", "paper"] = Field("standard", description="R7")
    hidden_units: int = Field(20, ge=1, le=4096, description="h (NSMC)")
    gamma: PositiveFloat = Field(1.0, description="adaptation gain (NSMC)")
    k_n: NonNegFloat = Field(0.01, description="sigma-modification leakage (NSMC)")
    adaptation_sign: Literal["lyapunov", "paper"] = Field("lyapunov", description="R14")
    control_law: Literal["restored", "paper"] = Field(
        "restored", description="R13: input gains of (26) restored or as printed")
    input_scale: InputScale = InputScale()
    nominal: NominalParams = NominalParams()

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    def gain_vector(self, which: str) -> tuple[float, float, float, float]:
        value = self.eta if which == "eta" else self.epsilon
        if value is None:
            value = GAIN_PROFILES[self.gains]
        if isinstance(value, (int, float)):
            return (float(value),) * 4
        return tuple(float(v) for v in value)


class SimConfig(Section):
    t_final: PositiveFloat = Field(120.0, description="[s]")
    dt: PositiveFloat = Field(0.001, description="integrator step [s] (RK4)")
    integrator: Literal["rk4", "rk45"] = "rk4"
    control: Literal["continuous", "sampled"] = Field(
        "continuous", description="controller in every stage, or zero-order hold at control_rate")
    control_rate: PositiveFloat = Field(1000.0, description="[Hz], sampled control only")
    log_interval: PositiveFloat = Field(0.01, description="[s], a multiple of dt")
    seed: int = Field(0, ge=0, description="seeds the network's hidden weights")
    max_step: PositiveFloat = Field(0.01, description="RK45 step bound [s]")
    rtol: PositiveFloat = Field(1e-7, description="RK45")
    atol: PositiveFloat = Field(1e-9, description="RK45")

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


class InitialState(Section):
    """Initial positions [m] (section 4 by default). ``null`` quad positions: at rest on the
    ground under the formation positions at t = 0; ``null`` payload position (P2): on the ground
    under the quads' centroid."""

    quad_positions: list[Vec3] | None = Field(
        [(0.0, 5.0, 0.0), (-3.0, 3.5, 0.0), (2.0, 2.0, 0.0)])
    quad_yaw: float = Field(0.0, description="initial yaw of every quad [rad]")
    payload_position: Vec3 | None = None


class Scenario(Section):
    """A complete, validated run description."""

    name: str = "custom"
    description: str = ""
    quadrotor: QuadrotorParams = QuadrotorParams()
    payload: PayloadParams = PayloadParams()
    cable: CableParams = CableParams()
    ground: GroundParams = GroundParams()
    formation: FormationParams = FormationParams()
    leader: Leader = RampLeader()
    plant: PlantConfig = PlantConfig()
    controller: ControllerConfig = ControllerConfig()
    sim: SimConfig = SimConfig()
    initial: InitialState = InitialState()

    @model_validator(mode="after")
    def _consistent(self):
        pos = self.initial.quad_positions
        if pos is not None and len(pos) != self.formation.n:
            raise ValueError(f"initial.quad_positions: {len(pos)} positions given for "
                             f"formation.n = {self.formation.n} quads (set it to null to start "
                             f"every quad on the ground under its formation position)")
        if self.sim.integrator == "rk45" and self.controller.kind == "smc_unknown" \
                and self.controller.switching == "sign":
            raise ValueError("sim.integrator: rk45 cannot integrate controller.switching = sign "
                             "(its step collapses; SPEC §8); use rk4")
        return self
