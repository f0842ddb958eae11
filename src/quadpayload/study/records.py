"""What the study keeps of one run (:class:`RunRecord`) and how the summary, the claims and the
report read its metrics: the worst quad of a quantity, or one value per quad."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from quadpayload.config.scenario import scenario_from_yaml
from quadpayload.config.schema import Scenario


@dataclass
class RunRecord:
    """What the study keeps of one run (everything the summary and the report need)."""

    run_id: str
    group: str                      # paper | cable | chatter | literal
    label: str                      # legend label
    source: str                     # shipped scenario id it starts from
    overrides: dict[str, Any]
    purpose: str = ""
    resolution: str | None = None   # R-id of a paper-literal variant
    status: str = "not run"         # completed | diverged | error
    message: str = ""
    status_time_s: float = float("nan")
    t_end_s: float = 0.0
    wall_time_s: float = float("nan")      # compile_time_s + run_time_s
    compile_time_s: float = float("nan")   # the kernels compiled or loaded from the cache
    run_time_s: float = float("nan")       # the simulation once they are
    metrics: dict[str, Any] = field(default_factory=dict)
    scenario_yaml: str = ""
    figures: list[str] = field(default_factory=list)   # paths relative to the study folder
    views: list[str] = field(default_factory=list)     # the viewer (.html), the animation (.gif)
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def scenario(self) -> Scenario | None:
        return scenario_from_yaml(self.scenario_yaml)

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    @property
    def has_metrics(self) -> bool:
        """Whether the run logged anything the metrics describe (a run that failed did not)."""
        return bool(self.metrics.get("quads"))

    def per_quad(self, metric: str, component: str) -> list[float]:
        """|``metric[component]``| of every quad, e.g. ``per_quad("steady_error_m", "x")``."""
        return [abs(q[metric][component]) for q in self.metrics.get("quads", [])]

    def worst(self, metric: str, *components: str) -> float:
        """The largest |``metric[c]``| over the quads and the ``components`` (NaN without
        metrics), e.g. ``worst("chattering_tv_per_s", "u1", "u2", "u3")``."""
        vals = [v for c in components for v in self.per_quad(metric, c)]
        return max(vals) if vals else float("nan")

    def payload_error(self, metric: str = "steady_error_m") -> float | None:
        """The norm of the payload's ``metric`` (x, y, z) [m]; None on a plant without one."""
        block = (self.metrics.get("payload") or {}).get(metric)
        if not block:
            return None
        return sum(float(block[a]) ** 2 for a in "xyz") ** 0.5

    def status_note(self) -> str:
        """`` [run status: message]`` for a run that did not complete, else nothing."""
        return "" if self.completed else f" [{self.run_id} {self.status}: {self.message}]"


def overrides_text(overrides: dict[str, Any]) -> str:
    """The overrides of a run as ``key=value`` words (the summary's ``overrides`` column)."""
    return " ".join(f"{k}={v}" for k, v in overrides.items())
