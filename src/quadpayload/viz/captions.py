"""The report's captions: one sentence per figure that states what it shows, with the run's
numbers where its metrics (``metrics.json``, :func:`quadpayload.sim.metrics.compute_metrics`)
are given, for the run figures of :mod:`quadpayload.viz.run_figures`, the overlays of
:mod:`quadpayload.viz.compare` and the comparison of the controllers that carry the payload
(:func:`carrying_caption`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

# what a figure shows, where no metrics are given
RUN_CAPTIONS = {
    "position_error": "The reaching phase on the left; on the right, zoomed to after it, the "
                      "steady offsets that remain{marks}.",
    "inputs": "The peaks at the start are marked on the left, the steady inputs are on the "
              "right{window}{marks}.",
    "attitude_error": "Roll, pitch and yaw errors of every quad, the transient beside the "
                      "whole run.",
    "trajectory": "The quads' and the payload's paths in the frame that follows the leader, "
                  "against the design formation.",
    "weights": "The norms of the network's output weights from Θ(0) = 0 on a log axis, one "
               "colour per output Θk.",
    "lumped": "Solid (true) against dashed (the controller's model) per surface, colour = quad: "
              "where the two meet, the model has the lumped term right (R12).",
    "surfaces": "The surfaces reach zero in the transient; the zoom and the log-scale V show "
                "what remains{window}.",
    "lyapunov": "V of eq. 16 on a log scale: its fall is the reaching phase, the labelled floor "
                "is numerical zero.",
    "formation": "Top-down, the quads at a few instants against the dashed design polygon, and "
                 "each quad's distance to its nearest neighbour against the safety line.",
    "tension": "Tensions against the static value and cable angles against α^d; the shaded "
               "intervals are slack cables.",
    "payload_error": "The payload's distance from its design position under the formation.",
}
COMPARISON_CAPTIONS = {
    "position_error": "The controllers' position errors side by side: the reaching phase on "
                      "the left, the steady offsets on the right.",
    "inputs": "The controllers' inputs side by side{window}.",
    "attitude_error": "The attitude errors of the controllers side by side.",
    "lyapunov": "Each controller's V on a log scale, down to the labelled floor.",
    "tension": "The cable tensions under each controller against one another.",
    "payload": "Per controller, the payload's position error, the team's closest quad-to-quad "
               "distance against the safety distance, and the largest and smallest cable "
               "tension (zero: a slack cable).",
}
MARKS = "; the paper's values are the labelled bands and lines"
WINDOW = "; the 0.2 s window shows the switching of the zero-order hold"
AXES = ("x", "y", "z")


def _number(value: Any) -> float | None:
    """``value`` as a finite float, or None."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _worst(metrics: Mapping, key: str, components) -> tuple[float, int, str] | None:
    """(value, quad, component) of the largest |``key[c]``| over the quads, or None."""
    best = None
    for q in metrics.get("quads") or []:
        for c in components:
            v = _number((q.get(key) or {}).get(c))
            if v is not None and (best is None or abs(v) > abs(best[0])):
                best = (v, int(q.get("quad", 0)), c)
    return best


def _steady_window(metrics: Mapping) -> str:
    a, b = (metrics.get("windows_used_s") or {}).get("steady") or (None, None)
    return f" (mean over {a:g}-{b:g} s)" if a is not None and b is not None else ""


def _metres(value: float) -> str:
    """A distance as the caption states it: three digits, or "< 0.001 m" for numerical zero."""
    return "< 0.001 m" if abs(value) < 5e-4 else f"{value:.3g} m"


def payload_error_norm(metrics: Mapping, key: str = "steady_error_m") -> float | None:
    """The norm [m] of the payload's ``key`` (x, y, z) in ``metrics``; None without one."""
    block = (metrics.get("payload") or {}).get(key)
    if not block:
        return None
    values = [_number(block.get(a)) for a in AXES]
    return math.sqrt(sum(v * v for v in values)) if None not in values else None


def _distances(metrics: Mapping) -> str:
    d = _number(metrics.get("min_quad_distance_m"))
    after = _number(metrics.get("min_quad_distance_after_transient_m"))
    if d is None:
        return ""
    text = f"quads come within {d:.2f} m of each other over the run"
    return text + (f", {after:.2f} m after the transient" if after is not None else "")


def _position(m: Mapping) -> str | None:
    worst = _worst(m, "steady_error_m", AXES)
    if worst is None:
        return None
    v, q, c = worst
    return (f"After the reaching phase (left) the largest steady offset is {v:+.3g} m in {c}, "
            f"quad {q}{_steady_window(m)}{{marks}}.")


# the steady thrust, by the name metrics.json gives it: the signed mean where it has one
STEADY_THRUST = (("steady_mean_u", "the mean u1"), ("steady_mean_abs_u", "the mean |u1|"),
                 ("steady_abs_u", "the mean |u1|"))


def _inputs(m: Mapping) -> str | None:
    peak = _worst(m, "peak_abs_u", ("u1",))
    if peak is None:
        return None
    text = f"The thrust peaks at |u1| = {abs(peak[0]):.3g} N (quad {peak[1]})"
    for key, what in STEADY_THRUST:
        steady = _worst(m, key, ("u1",))
        if steady is not None:
            text += f"; {what} at the end is {steady[0]:.3g} N{_steady_window(m)}"
            break
    return text + "{window}{marks}."


def _trajectory(m: Mapping) -> str | None:
    d = _distances(m)
    qp = _number(m.get("min_quad_payload_distance_m"))
    if not d:
        return None
    text = "The paths in the frame that follows the leader; " + d
    return text + (f", and within {qp:.2f} m of the payload." if qp is not None else ".")


def _formation(m: Mapping) -> str | None:
    d = _distances(m)
    if not d:
        return None
    return ("Top-down, the quads at a few instants against the dashed design polygon; "
            f"{d} (the dotted red line is the safety distance).")


def _tension(m: Mapping) -> str | None:
    top = _number(m.get("max_tension_n"))
    if top is None:
        return None
    return (f"The largest cable tension is {top:.3g} N; the dashed lines are the static "
            "tension and α^d, the shaded intervals slack cables.")


def _payload(m: Mapping) -> str | None:
    steady = payload_error_norm(m)
    rms = payload_error_norm(m, "rms_error_m")
    if steady is None:
        return None
    text = f"The payload settles {_metres(steady)} from its design position{_steady_window(m)}"
    return text + (f"; the RMS error over the run is {_metres(rms)}." if rms is not None
                   else ".")


# figure -> the sentence stated with the run's metrics (None where they lack the numbers)
WITH_METRICS: dict[str, Callable[[Mapping], str | None]] = {
    "position_error": _position, "inputs": _inputs, "trajectory": _trajectory,
    "formation": _formation, "tension": _tension, "payload_error": _payload,
}


def figure_caption(name: str, *, sampled: bool = False, paper_values: bool = False,
                   comparison: bool = False, metrics: Mapping | None = None) -> str:
    """The sentence for figure ``name`` (a run figure or, with ``comparison``, an overlay);
    ``sampled``: the figure has the switching window, ``paper_values``: it carries the paper's
    values, ``metrics``: the run's ``metrics.json``, whose numbers the sentence then states.
    An unknown name gets a plain sentence naming it."""
    text = None
    if metrics and not comparison and name in WITH_METRICS:
        text = WITH_METRICS[name](metrics)
    if text is None:
        table = COMPARISON_CAPTIONS if comparison else RUN_CAPTIONS
        text = table.get(name, f"The figure '{name}'.")
    return text.format(marks=MARKS if paper_values else "", window=WINDOW if sampled else "")


def carrying_caption(runs: Mapping[str, Mapping], safety_m: float | None = None) -> str:
    """The caption of the comparison of the controllers that carry the payload: ``runs`` maps
    a run's label to its ``metrics.json``; ``safety_m`` the safety distance [m]."""
    steady = {k: payload_error_norm(m) for k, m in runs.items()}
    steady = {k: v for k, v in steady.items() if v is not None}
    closest = {k: _number(m.get("min_quad_distance_m")) for k, m in runs.items()}
    closest = {k: v for k, v in closest.items() if v is not None}
    tension = {k: _number(m.get("max_tension_n")) for k, m in runs.items()}
    tension = {k: v for k, v in tension.items() if v is not None}
    parts = [f"{len(runs)} controllers carry the payload on P2"]
    if steady:
        best, worst = min(steady, key=steady.get), max(steady, key=steady.get)
        parts.append(f"the payload settles closest to its design position under {best} "
                     f"({_metres(steady[best])}) and farthest under {worst} "
                     f"({_metres(steady[worst])})")
    if closest:
        near = min(closest, key=closest.get)
        text = f"two quads come closest under {near} ({closest[near]:.2f} m)"
        if safety_m is not None:
            below = [k for k, v in closest.items() if v < safety_m]
            text += (f", closer than the safety distance of {safety_m:.2f} m under "
                     + ", ".join(below) if below else
                     f", no run closer than the safety distance of {safety_m:.2f} m")
        parts.append(text)
    if tension:
        top = max(tension, key=tension.get)
        parts.append(f"the largest cable tension is {tension[top]:.3g} N, under {top}")
    return "; ".join(parts) + "."
