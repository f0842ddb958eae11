"""How a run is named and cited on its figures: one table of presentation data per controller
kind (:data:`CONTROLLER_LOOKS`: colour, the paper's figure numbers and reported values, what the
controller's model of the lumped dynamics is), the plant names, the one-line description of a
run, and the paper's figure references that titles and panels carry.

The paper's figures per controller are those of its section 4; the attitude errors, the 3D
trajectories and the network weights are shown there for the NSMC alone, so other
controllers' titles cite none.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import xarray as xr

from quadpayload.config.scenario import scenario_from_yaml
from quadpayload.config.schema import Scenario
from quadpayload.viz.style import CONTROLLER_COLORS


@dataclass(frozen=True)
class PaperMark:
    """A value the paper reports, drawn on the matching figure so a claim can be checked by
    eye (the same numbers are the claims' ``paper_values``, study/reproduce/claims.py).

    figure, panel : the run figure (a key of ``run_figures.RUN_FIGURES``) and its row
    low, high : a band; ``low == high`` is a line
    label : the text beside it ("paper: ...")
    phase : "peak" (drawn on the transient) or "steady" (on the whole run)
    gains : the mark applies only to runs with these controller gains (the paper's peaks need
        its gain magnitudes, R9); None: to every run of the controller
    """

    figure: str
    panel: int
    low: float
    high: float
    label: str
    phase: str = "steady"
    gains: str | None = None


@dataclass(frozen=True)
class ControllerLook:
    """Presentation data of one controller kind.

    color : the controller's colour wherever runs share an axis (``style.CONTROLLER_COLORS``;
        None: one of the spare colours)
    model : what the controller's model of the lumped dynamics is (legend of the lumped figure)
    paper_figures : figure name (a key of ``run_figures.RUN_FIGURES``) -> the paper's figure
        numbers, "7-9" for one figure per panel or "31" for one figure
    learns_weights : the controller adapts network weights, so the weight-norm figure applies
        (the other sliding-mode controllers log the same, all-zero, columns)
    paper_marks : the values the paper reports for this controller (:class:`PaperMark`)
    """

    color: str | None
    model: str
    paper_figures: Mapping[str, str] = field(default_factory=dict)
    learns_weights: bool = False
    paper_marks: tuple[PaperMark, ...] = ()


# the paper's section-4 text: SMC known, x errors 0.84-1 m, y about 0.5 m for quads 2 and 3,
# u1 about 250 N at the start and 16 N after, u4 about 55 N m; SMC unknown, u4 about 110 N m;
# NSMC, u1 below 40 N. The peaks follow from the paper's gain magnitudes (R9).
PAPER_GAINS = "paper-magnitudes"
CONTROLLER_LOOKS: dict[str, ControllerLook] = {
    "smc_known": ControllerLook(
        CONTROLLER_COLORS["smc_known"], "known model (the truth)",
        {"position_error": "7-9", "inputs": "10-13"},
        paper_marks=(
            PaperMark("position_error", 0, 0.84, 1.0, "paper: steady x error 0.84-1 m"),
            PaperMark("position_error", 1, 0.5, 0.5, "paper: y ≈ 0.5 m (quads 2, 3)"),
            PaperMark("inputs", 0, 250.0, 250.0, "paper: u1 ≈ 250 N at the start", "peak",
                      PAPER_GAINS),
            PaperMark("inputs", 0, 16.0, 16.0, "paper: u1 ≈ 16 N steady"),
            PaperMark("inputs", 3, 55.0, 55.0, "paper: u4 ≈ 55 N·m at the start", "peak",
                      PAPER_GAINS))),
    "smc_unknown": ControllerLook(
        CONTROLLER_COLORS["smc_unknown"], "nominal model",
        {"position_error": "14-16", "inputs": "17-20"},
        paper_marks=(
            PaperMark("inputs", 3, 110.0, 110.0, "paper: u4 ≈ 110 N·m at the start", "peak",
                      PAPER_GAINS),)),
    "nsmc": ControllerLook(
        CONTROLLER_COLORS["nsmc"], "network estimate",
        {"position_error": "21-23", "inputs": "27-30", "attitude_error": "24-26",
         "trajectory": "31", "weights": "32"},
        learns_weights=True,
        paper_marks=(PaperMark("inputs", 0, 40.0, 40.0, "paper: u1 < 40 N", "peak"),)),
    "geometric": ControllerLook(CONTROLLER_COLORS["geometric"], "payload model"),
    "pid": ControllerLook(CONTROLLER_COLORS["pid"], "no model"),
    "none": ControllerLook(CONTROLLER_COLORS["none"], "controller's model"),
}
# a kind without an entry (a controller added by a plug-in)
DEFAULT_LOOK = ControllerLook(None, "controller's model")

PLANT_NAMES = {"paper": "P1 (paper's eq. 8)", "cable": "P2 (cable plant)"}


def controller_look(kind: str) -> ControllerLook:
    """The presentation data of a controller kind (:data:`DEFAULT_LOOK` for an unlisted one)."""
    return CONTROLLER_LOOKS.get(kind, DEFAULT_LOOK)


def controller_name(kind: str) -> str:
    """A controller's label, as its part declares it (the kind where none is registered)."""
    from quadpayload.core import stages

    try:
        return stages.get("controller", kind).label or kind
    except KeyError:
        return kind


def scenario_of(ds: xr.Dataset) -> Scenario | None:
    """The run's scenario, parsed from the dataset's ``scenario`` attribute (None if absent)."""
    return scenario_from_yaml(ds.attrs.get("scenario"))


def run_label(ds: xr.Dataset) -> str:
    """The run's name (its scenario's), the first words of every title."""
    return str(ds.attrs.get("scenario_name", "run"))


def diverged(ds: xr.Dataset) -> bool:
    """True when the run ended early (diverged or invalid)."""
    return ds.attrs.get("status", "completed") != "completed"


def quad_names(ds: xr.Dataset) -> list[str]:
    """Legend names of the quads, the leader marked."""
    return [f"quad {int(q)}" + (" (leader)" if int(q) == 1 else "")
            for q in ds["quad"].values]


def controller_options(s) -> list[str]:
    """The options beyond the paper's form that a run's controller has on, in words."""
    c = s.controller
    out = []
    if getattr(c, "tracking", "paper") == "tilt":
        out.append(f"tilt feed-forward (force: {c.tilt.force_estimate})")
    network = getattr(c, "network", None)
    if network is not None and network.mode == "residual":
        out.append("residual network")
    if network is not None and network.basis == "rbf":
        out.append("RBF network")
    if getattr(c, "surface", "paper") == "integral":
        out.append("integral surfaces")
    if getattr(c, "switching", "") == "super_twisting":
        out.append("super-twisting")
    if getattr(c, "payload_integral", False):
        out.append("payload integral")
    if s.reference.smooth_start > 0.0:
        out.append(f"{s.reference.smooth_start:g} s smooth start")
    return out


def describe(ds: xr.Dataset) -> str:
    """One line: controller and its options, plant, control mode, gains, status."""
    s = scenario_of(ds)
    ctrl = controller_name(ds.attrs.get("controller", "?"))
    plant = PLANT_NAMES.get(ds.attrs.get("plant", ""), ds.attrs.get("plant", "?"))
    parts = [ctrl, *(controller_options(s) if s is not None else []), plant]
    if s is not None:
        if s.sim.control == "sampled":
            parts.append(f"{s.sim.control_rate:g} Hz zero-order hold")
        else:
            parts.append("continuous-time control")
        if hasattr(s.controller, "gain_vector"):   # the sliding-mode controllers
            eta = s.controller.gain_vector("eta")
            parts.append(f"eta = {eta[0]:g}" if len(set(eta)) == 1 else f"eta = {eta}")
    status = ds.attrs.get("status", "completed")
    if status != "completed":
        parts.append(str(ds.attrs.get("status_message", status)))
    return ", ".join(parts)


def paper_marks(ds: xr.Dataset, figure: str) -> list[PaperMark]:
    """The paper's values to draw on ``figure`` of this run (:func:`paper_marks_for`)."""
    s = scenario_of(ds)
    return paper_marks_for(ds.attrs.get("controller", ""), ds.attrs.get("plant", ""),
                           getattr(s.controller, "gains", None) if s is not None else None,
                           figure)


def paper_marks_for(controller: str, plant: str, gains: str | None,
                    figure: str) -> list[PaperMark]:
    """The paper's values on ``figure`` of a run of ``controller``: on the paper's plant P1
    alone (the paper simulates nothing else), those whose gains the run has."""
    if plant != "paper":
        return []
    return [m for m in controller_look(controller).paper_marks
            if m.figure == figure and (m.gains is None or m.gains == gains)]


def _paper_figures(ds: xr.Dataset, figure: str) -> str | None:
    """The paper's figure numbers of ``figure`` for the run's own controller (None if none)."""
    return controller_look(ds.attrs.get("controller", "")).paper_figures.get(figure)


def paper_ref(ds: xr.Dataset, figure: str) -> str:
    """' (paper Figs. 21-23)' for the paper's own runs, ' (cf. paper Figs. ...)' for other runs
    of the same controller, '' where the paper shows the figure for another controller only."""
    nums = _paper_figures(ds, figure)
    if nums is None:
        return ""
    s = scenario_of(ds)
    own = (ds.attrs.get("plant") == "paper" and s is not None and s.sim.control == "continuous"
           and s.controller.gains == "default")
    word = "Figs." if "-" in nums else "Fig."
    return f" (paper {word} {nums})" if own else f" (cf. paper {word} {nums})"


def panel_refs(ds: xr.Dataset, figure: str, count: int) -> list[str]:
    """Per-panel paper figure numbers ('Fig. 21', or 'cf. Fig. 21'), empty strings if none."""
    ref = paper_ref(ds, figure)
    nums = _paper_figures(ds, figure)
    if nums is None or "-" not in nums:
        return [""] * count
    lo, hi = (int(v) for v in nums.split("-"))
    if hi - lo + 1 != count:
        return [""] * count
    word = "cf. Fig." if "cf." in ref else "Fig."
    return [f"{word} {k}" for k in range(lo, hi + 1)]
