"""A kernel compiles to the same code whichever caller compiles it first (issue 27, item 2):
numba inherits an unset ``forceinline`` from the first caller, and the on-disk cache keys an
overload by signature and bytecode only, so an inherited flag would make the cached code, and a
run's last bits, depend on the cache's history."""

import sys

import llvmlite.binding as llvm
import numba
import numpy as np
from numba.core.registry import CPUDispatcher

import quadpayload.core.builtin  # noqa: F401  (every part)
import quadpayload.sim.engine  # noqa: F401  (the entry points)
from quadpayload.core.formation import leader_state


def test_every_kernel_pins_forceinline():
    modules = [(name, mod) for name, mod in list(sys.modules.items())
               if name.startswith("quadpayload.")]
    unpinned = sorted({f"{name}.{obj.py_func.__name__}" for name, mod in modules
                       for obj in vars(mod).values()
                       if isinstance(obj, CPUDispatcher)
                       and "forceinline" not in obj.targetoptions})
    assert not unpinned


def _attributes(disp):
    """The LLVM attributes of the compiled function itself (alwaysinline or not)."""
    (ir,) = disp.inspect_llvm().values()
    name = disp.overloads[disp.signatures[0]].fndesc.mangled_name
    return sorted(str(a) for a in llvm.parse_assembly(ir).get_function(name).attributes)


def test_first_caller_does_not_change_the_code():
    options = {k: v for k, v in leader_state.targetoptions.items() if k != "nopython"}
    options["cache"] = False
    from_python = numba.njit(**options)(leader_state.py_func)
    from_overload = numba.njit(**options)(leader_state.py_func)

    @numba.njit(forceinline=True, _nrt=False)   # as a dispatch overload compiles its kernel
    def caller(t, traj, out):
        from_overload(t, traj, out)

    traj, out = np.zeros(64), np.zeros(12)
    from_python(0.0, traj, out)
    caller(0.0, traj, out)
    assert _attributes(from_python) == _attributes(from_overload)
