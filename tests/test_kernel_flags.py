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
from quadpayload.core.trajectories.ramp import RampParams, _ramp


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
    options = {k: v for k, v in _ramp.targetoptions.items() if k != "nopython"}
    options["cache"] = False
    from_python = numba.njit(**options)(_ramp.py_func)
    from_overload = numba.njit(**options)(_ramp.py_func)

    @numba.njit(forceinline=True, _nrt=False)   # as a dispatch overload compiles its kernel
    def caller(p, t, out):
        from_overload(p, t, out)

    p, out = RampParams(np.zeros(3), np.ones(3), 0.5, 0.0), np.zeros(12)
    from_python(p, 0.0, out)
    caller(p, 0.0, out)
    assert _attributes(from_python) == _attributes(from_overload)
