"""quadpayload: N interconnected quadrotors carrying a suspended payload, the paper's formation
geometry, its three sliding-mode controllers, and a physical cable plant.

Quick use::

    import quadpayload as qp
    scenario = qp.load_scenario("paper-nsmc", {"sim.t_final": 10})
    result = qp.simulate(scenario)
    result.save("out/paper-nsmc")
"""

from importlib import import_module as _import_module

# The public names, each as "submodule:attribute". They are imported on first use (PEP 562), so
# that ``import quadpayload`` (and with it the command line's ``--help``) does not pay for numba,
# scipy, xarray or pydantic. To export a name, add one line here.
_LAZY: dict[str, str] = {
    "Result": "sim.results:Result",
    "Scenario": "config.schema:Scenario",
    "ScenarioError": "config.scenario:ScenarioError",
    "check_actuators": "sim.check:check_actuators",
    "check_controller": "sim.check:check_controller",
    "check_plant": "sim.check:check_plant",
    "check_trajectory": "sim.check:check_trajectory",
    "formation_offsets": "core.formation:formation_offsets",
    "formation_positions": "core.formation:formation_positions",
    "load_result": "sim.store:load_result",
    "load_scenario": "config.scenario:load_scenario",
    "register": "core.stages:register",
    "scenario_yaml": "config.scenario:scenario_yaml",
    "shipped_ids": "config.scenario:shipped_ids",
    "simulate": "sim.simulation:simulate",
    "simulate_batch": "sim.batch:simulate_batch",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    try:
        module, _, attr = _LAZY[name].partition(":")
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    try:
        imported = _import_module(f"{__name__}.{module}")
    except AttributeError as exc:  # a bug inside that module, not a missing name here: say so
        raise ImportError(f"importing {__name__}.{module} (for {name!r}) failed: {exc}") from exc
    value = getattr(imported, attr)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


def _register_envs() -> None:
    _import_module(f"{__name__}.envs.registration").register_envs()


class _GymnasiumHook:
    """Registers quadpayload/Transport-v0 (quadpayload.envs) as soon as Gymnasium's registry
    is imported, so ``import quadpayload`` never pays for Gymnasium's import itself."""

    watched = "gymnasium.envs.registration"

    def find_spec(self, name, path=None, target=None):
        if name != self.watched:
            return None
        from importlib.machinery import PathFinder

        spec = PathFinder.find_spec(name, path)
        if spec is None or spec.loader is None:
            return spec
        run = spec.loader.exec_module

        def exec_module(module):
            run(module)
            _register_envs()

        spec.loader.exec_module = exec_module
        return spec


if "gymnasium.envs.registration" in __import__("sys").modules:
    _register_envs()
else:
    __import__("sys").meta_path.insert(0, _GymnasiumHook())
