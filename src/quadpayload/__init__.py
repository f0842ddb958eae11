"""quadpayload: N interconnected quadrotors carrying a suspended payload, the paper's formation
geometry, its three sliding-mode controllers, and a physical cable plant.

Quick use::

    import quadpayload as qp
    scenario = qp.load_scenario("paper-nsmc", {"sim.t_final": 10})
    result = qp.simulate(scenario)
    result.save("out/paper-nsmc")
"""

from .config import Scenario
from .formation import formation_offsets, formation_positions
from .results import Result, load_result
from .scenario import ScenarioError, load_scenario, scenario_yaml, shipped_ids
from .simulation import simulate

__all__ = ["Result", "Scenario", "ScenarioError", "formation_offsets", "formation_positions",
           "load_result", "load_scenario", "scenario_yaml", "shipped_ids", "simulate"]
