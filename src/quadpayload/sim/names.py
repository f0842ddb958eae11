"""The names of the field study's condition axes and outcome measures, each once, with its
words and unit: for the study that varies and measures them (``study/field``) and for the
figures that draw them (``viz/field_plots.py``)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ConditionAxis:
    """One condition axis: its name in words and, for a numeric one, the label of its level
    (None: its levels are categories, e.g. trajectories)."""

    words: str
    level: str | None = None
    by_default: bool = True   # False: run only when asked for (``--axes``)


# in the order the study runs and lists them
AXES: dict[str, ConditionAxis] = {
    "nominal": ConditionAxis("nominal"),
    "payload_mass": ConditionAxis("payload mass", "payload mass [kg]"),
    "mismatch": ConditionAxis("model mismatch", "model mismatch level [-]"),
    "wind": ConditionAxis("wind", "wind intensity [-] (0 none, 1 light, 2 moderate, 3 severe)"),
    "sensing": ConditionAxis("sensing", "sensing degradation level [-]"),
    "rotor_fault": ConditionAxis("rotor fault", "rotor fault level [-]"),
    "n_quads": ConditionAxis("number of quads", "number of quads N [-]"),
    "trajectory": ConditionAxis("trajectory"),
    # the point mass against the rigid box (docs/model.md): asked for by name, so the default
    # study stays the one its stored results and tuned gains were made on
    "payload": ConditionAxis("payload model", by_default=False),
}


@dataclass(frozen=True)
class Measure:
    """One outcome measure of a run: its ``unit`` ("1" for a share), what it is, its name
    with the unit (a figure's title) and the short label of an axis that shows it."""

    unit: str
    description: str
    label: str
    axis: str


# in the order of the runs table's columns
MEASURES: dict[str, Measure] = {
    "payload_rms_m": Measure(
        "m", "RMS of the payload's position error norm after the transient",
        "payload RMS tracking error [m]", "RMS |e| [m]"),
    "payload_steady_m": Measure(
        "m", "norm of the payload's mean position error over the steady window",
        "payload steady tracking error [m]", "steady |e| [m]"),
    "formation_rms_m": Measure(
        "m", "RMS of the quads' position error norms after the transient",
        "formation RMS error [m]", "RMS error [m]"),
    "min_separation_m": Measure(
        "m", "smallest distance between two quads after the transient",
        "smallest quad-quad separation [m]", "distance [m]"),
    "saturation_share": Measure(
        "1", "largest share of a quad's logged samples with a rotor at a limit",
        "share of rotor commands saturated [-]", "share [-]"),
    "thrust_impulse_ns": Measure(
        "N s", "the team's thrust integrated over the run, int sum_i u1_i dt (a proxy of "
               "the energy spent)",
        "team thrust impulse, integral of sum u1 dt [N s]", "impulse [N s]"),
    "chattering": Measure(
        "N/s", "total variation per second of u2 and u3 after the transient, mean over quads "
               "and the two inputs",
        "chattering: total variation of u2, u3 [N/s]", "TV [N/s]"),
    "settle_time_s": Measure(
        "s", "time from which the payload error norm stays within the success bound (NaN: "
             "never)",
        "settling time [s]", "time [s]"),
}

# the label of a field-study contestant with its shipped tuned gains: "<label> (tuned)"
# beside "<label>", the same contestant with its hand-set defaults (docs/tuning.md)
TUNED_SUFFIX = " (tuned)"


def untuned(label: str) -> str:
    """The label of the contestant a tuned one was tuned from (``label`` itself otherwise)."""
    return label.removesuffix(TUNED_SUFFIX)
