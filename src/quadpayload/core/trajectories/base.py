"""The contract of a leader trajectory, its registration, and the generic function
:func:`leader_state` that the reference stage calls for whichever trajectory a scenario selects.

A trajectory is one module that defines a subclass of :class:`Trajectory` and registers an
instance with :func:`register`. It declares, in one place:

- ``section``: its ``leader:`` section, a subclass of
  :class:`~quadpayload.config.leader.LeaderSection` with ``kind: Literal["<kind>"]`` and its
  keys (units and descriptions by ``quantity``),
- ``params_type`` and ``params(section)``: its parameter bundle, a ``namedtuple`` whose class
  is the trajectory's own,
- ``kernel()``: its compiled function ``(p, t, out)``, which writes every entry of the row
  ``out`` (NREF,) (layout ``R_*``): the leader's desired position [m], velocity [m/s] and
  acceleration [m/s^2] in the world frame, its yaw [rad], yaw rate [rad/s] and yaw acceleration
  [rad/s^2] at time ``t`` [s], all analytic.

:func:`leader_state` is a numba ``overload`` that finds the trajectory by the type of its bundle
at compile time and calls its kernel, as the stage functions of ``core.dispatch`` do for parts:
no integer codes, no if-chain, and a new trajectory is one new module. Called from Python, it
dispatches on the bundle's class at run time and calls the same kernel.
"""

from __future__ import annotations

from typing import ClassVar

from numba.extending import overload

from quadpayload.config import registry
from quadpayload.config.leader import LeaderSection
from quadpayload.core import layout as L
from quadpayload.core.dispatch import _INLINED
from quadpayload.core.numerics import kernel
from quadpayload.core.stages import PartError, check_kernel

# the positional parameters of a trajectory's kernel
KERNEL = ("p", "t", "out")


class Trajectory:
    """Base of every leader trajectory; see the module docstring for the contract."""

    kind: ClassVar[str] = ""
    label: ClassVar[str] = ""
    section: ClassVar[type[LeaderSection]] = LeaderSection
    params_type: ClassVar[type] = tuple

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.kind and cls.kernel is Trajectory.kernel:  # a concrete trajectory without one
            raise PartError(f"{cls.__module__}.{cls.__qualname__} (trajectory {cls.kind!r}): "
                            f"no kernel(); a trajectory provides kernel() -> "
                            f"kernel({', '.join(KERNEL)})")

    def params(self, section: LeaderSection):
        raise NotImplementedError

    def kernel(self):
        raise NotImplementedError


def register(trajectory: Trajectory) -> Trajectory:
    """Register a trajectory under its kind in the registry of parts (a later registration of
    the same kind replaces the earlier one); its section becomes ``leader.kind: <kind>``.
    Returns the trajectory, so that a module can write ``CIRCLE = register(Circle())``."""
    name = type(trajectory).__name__
    if not trajectory.kind:
        raise ValueError(f"{name}: a trajectory needs a kind")
    if not (isinstance(trajectory.section, type) and issubclass(trajectory.section, LeaderSection)):
        raise TypeError(f"trajectory {trajectory.kind!r}: its section must subclass LeaderSection")
    if not hasattr(trajectory.params_type, "_fields"):
        raise TypeError(f"{name}: params_type must be a namedtuple class of its own")
    owner = registry.trajectory_owner(trajectory.params_type)
    if owner is not None and owner.kind != trajectory.kind:
        raise ValueError(f"{name}: params_type {trajectory.params_type.__name__} is the bundle "
                         f"of trajectory {owner.kind!r} already")
    check_kernel(f"{name} (trajectory {trajectory.kind!r})", "kernel", trajectory.kernel(),
                 KERNEL, "a trajectory kernel")
    registry.add_trajectory(trajectory)
    return trajectory


def unregister(kind: str) -> None:
    """Forget the trajectory ``kind`` (no error if none is registered)."""
    registry.remove_trajectory(kind)


def get(kind: str) -> Trajectory:
    """The registered trajectory named ``kind``."""
    known = registry.trajectories()
    try:
        return known[kind]
    except KeyError:
        raise KeyError(f"no trajectory named {kind!r}; registered: "
                       f"{', '.join(known)}") from None


def kinds() -> tuple[str, ...]:
    """Kinds of the registered trajectories, in registration order."""
    return tuple(registry.trajectories())


def trajectory_params(scenario):
    """The parameter bundle of ``scenario``'s leader trajectory."""
    return get(scenario.leader.kind).params(scenario.leader)


def trajectory_of(params) -> Trajectory:
    """The trajectory whose parameter bundle ``params`` is (Python path)."""
    owner = registry.trajectory_owner(type(params))
    if owner is None:
        raise KeyError(f"no registered trajectory has the bundle {type(params).__name__}")
    return owner


# --- the generic function: Python dispatch here, compile-time dispatch in the overload ----------

def leader_state(p, t, out):
    """The leader's desired state at time ``t`` [s] into ``out`` (NREF,) (layout ``R_*``), by
    the kernel of the trajectory whose bundle ``p`` is."""
    trajectory_of(p).kernel()(p, t, out)


@overload(leader_state, jit_options=_INLINED)
def _leader_state(p, t, out):
    fn = registry.trajectory_owner(p.instance_class).kernel()

    def impl(p, t, out):
        fn(p, t, out)
    return impl


# --- what several trajectories share ----------------------------------------------------------

@kernel(forceinline=True)
def clear(out):
    """Zero the whole row: a trajectory writes only the entries that are not zero."""
    for k in range(L.NREF):
        out[k] = 0.0


@kernel(forceinline=True)
def yaw_at_rate(yaw, yaw_rate, t, out):
    """Zero the row, then the yaw rows of a yaw turning at a constant rate: psi_d = yaw +
    yaw_rate t, its rate ``yaw_rate`` (section ``YawAtRate``)."""
    clear(out)
    out[L.R_PSI] = yaw + yaw_rate * t
    out[L.R_PSID] = yaw_rate
