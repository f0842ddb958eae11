"""The generic stage functions: ``reference``, ``sense``, ``control``, ``actuate``, the plant's
and the environment's functions. Each is a Python function that finds the part of its parameter
bundle (the Python path), and a ``numba.extending.overload`` that finds it from the bundle's numba
type and calls the part's kernel, so the engine's compiled integrator is specialised on its
parts at compile time, without an if-chain (docs/extending.md).
"""

from __future__ import annotations

from numba.extending import overload

from quadpayload.core.numerics import FASTMATH
from quadpayload.core.stages import _part_of_type, part_of

# the generic functions are compiled as functions of their own, marked for LLVM to inline (a
# call would pass every bundle by value); the part's kernel they call is a compiled, cached
# function of its own too (numerics.kernel), which LLVM inlines in turn
_INLINED = {"forceinline": True, "fastmath": FASTMATH, "error_model": "numpy"}


# --- the generic stage functions: Python dispatch here, compile-time dispatch in overloads -------

def reference(p, t, out):
    part_of(p).reference_kernel()(p, t, out)


@overload(reference, jit_options=_INLINED)
def _reference(p, t, out):
    fn = _part_of_type(p).reference_kernel()

    def impl(p, t, out):
        fn(p, t, out)
    return impl


def sense(p, t, y, trig, work, meas, meas_trig):
    part_of(p).sense_kernel()(p, t, y, trig, work, meas, meas_trig)


@overload(sense, jit_options=_INLINED)
def _sense(p, t, y, trig, work, meas, meas_trig):
    fn = _part_of_type(p).sense_kernel()

    def impl(p, t, y, trig, work, meas, meas_trig):
        fn(p, t, y, trig, work, meas, meas_trig)
    return impl


def sensor_diagnostics(p, t, meas, meas_trig, work, out):
    part_of(p).diagnostics_kernel()(p, t, meas, meas_trig, work, out)


@overload(sensor_diagnostics, jit_options=_INLINED)
def _sensor_diagnostics(p, t, meas, meas_trig, work, out):
    fn = _part_of_type(p).diagnostics_kernel()

    def impl(p, t, meas, meas_trig, work, out):
        fn(p, t, meas, meas_trig, work, out)
    return impl


def passes_through(p):
    """True for a sensors or actuators part that hands its input on unchanged (the engine then
    uses the input itself, without a copy; a compile-time constant in the kernels)."""
    return part_of(p).passthrough


@overload(passes_through, jit_options=_INLINED)
def _passes_through(p):
    value = bool(_part_of_type(p).passthrough)

    def impl(p):
        return value
    return impl


def control(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate):
    part = part_of(p)
    fn = part.control_kernel(part_of(plant))
    if not part.reads_plant:
        plant, plant_work = (), ()
    fn(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate)


# a controller that does not read the plant (Controller.reads_plant) gets empty tuples for its
# bundles, so its kernels compile once for every plant
@overload(control, jit_options=_INLINED)
def _control(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate):
    part = _part_of_type(p)
    fn = part.control_kernel(_part_of_type(plant))
    if not part.reads_plant:
        def impl(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate):
            fn(p, t, meas, trig, ref, z, work, (), (), u, z_rate)
        return impl

    def impl(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate):
        fn(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate)
    return impl


def controller_diagnostics(p, t, y, trig, ref, z, work, plant, plant_work, u, out):
    part = part_of(p)
    fn = part.diagnostics_kernel(part_of(plant))
    if not part.reads_plant:
        plant, plant_work = (), ()
    fn(p, t, y, trig, ref, z, work, plant, plant_work, u, out)


@overload(controller_diagnostics, jit_options=_INLINED)
def _controller_diagnostics(p, t, y, trig, ref, z, work, plant, plant_work, u, out):
    part = _part_of_type(p)
    fn = part.diagnostics_kernel(_part_of_type(plant))
    if not part.reads_plant:
        def impl(p, t, y, trig, ref, z, work, plant, plant_work, u, out):
            fn(p, t, y, trig, ref, z, work, (), (), u, out)
        return impl

    def impl(p, t, y, trig, ref, z, work, plant, plant_work, u, out):
        fn(p, t, y, trig, ref, z, work, plant, plant_work, u, out)
    return impl


def actuate(p, t, u_cmd, x, work, u, x_rate):
    part_of(p).actuate_kernel()(p, t, u_cmd, x, work, u, x_rate)


@overload(actuate, jit_options=_INLINED)
def _actuate(p, t, u_cmd, x, work, u, x_rate):
    fn = _part_of_type(p).actuate_kernel()

    def impl(p, t, u_cmd, x, work, u, x_rate):
        fn(p, t, u_cmd, x, work, u, x_rate)
    return impl


def actuator_diagnostics(p, t, u_cmd, x, work, u, out):
    part_of(p).diagnostics_kernel()(p, t, u_cmd, x, work, u, out)


@overload(actuator_diagnostics, jit_options=_INLINED)
def _actuator_diagnostics(p, t, u_cmd, x, work, u, out):
    fn = _part_of_type(p).diagnostics_kernel()

    def impl(p, t, u_cmd, x, work, u, out):
        fn(p, t, u_cmd, x, work, u, out)
    return impl


def plant_prepare(p, y, work):
    part_of(p).prepare_kernel()(p, y, work)


@overload(plant_prepare, jit_options=_INLINED)
def _plant_prepare(p, y, work):
    fn = _part_of_type(p).prepare_kernel()

    def impl(p, y, work):
        fn(p, y, work)
    return impl


def plant_forces(p, t, y, u, work):
    part_of(p).forces_kernel()(p, t, y, u, work)


@overload(plant_forces, jit_options=_INLINED)
def _plant_forces(p, t, y, u, work):
    fn = _part_of_type(p).forces_kernel()

    def impl(p, t, y, u, work):
        fn(p, t, y, u, work)
    return impl


def plant_derivative(p, env, t, y, u, work, dy):
    part_of(p).derivative_kernel()(p, env, t, y, u, work, dy)


@overload(plant_derivative, jit_options=_INLINED)
def _plant_derivative(p, env, t, y, u, work, dy):
    fn = _part_of_type(p).derivative_kernel()

    def impl(p, env, t, y, u, work, dy):
        fn(p, env, t, y, u, work, dy)
    return impl


def plant_diagnostics(p, y, u, work, out):
    part_of(p).diagnostics_kernel()(p, y, u, work, out)


@overload(plant_diagnostics, jit_options=_INLINED)
def _plant_diagnostics(p, y, u, work, out):
    fn = _part_of_type(p).diagnostics_kernel()

    def impl(p, y, u, work, out):
        fn(p, y, u, work, out)
    return impl


def environment_forces(p, t, y, fext, payload_force):
    part_of(p).forces_kernel()(p, t, y, fext, payload_force)


@overload(environment_forces, jit_options=_INLINED)
def _environment_forces(p, t, y, fext, payload_force):
    fn = _part_of_type(p).forces_kernel()

    def impl(p, t, y, fext, payload_force):
        fn(p, t, y, fext, payload_force)
    return impl
