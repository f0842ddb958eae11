"""One sentence per figure saying what to see in it (the report's captions), for the run
figures of :mod:`quadpayload.viz.run_figures` and the overlays of :mod:`quadpayload.viz.compare`.
"""

from __future__ import annotations

RUN_CAPTIONS = {
    "position_error": "The reaching phase on the left; on the right, zoomed to after it, the "
                      "steady offsets that remain{marks}.",
    "inputs": "The peaks at the start are marked on the left, the steady inputs are on the "
              "right{window}{marks}.",
    "attitude_error": "Roll and pitch keep the small tilt that the steady x offset holds "
                      "against (errata, structural offset); yaw goes to zero.",
    "trajectory": "The paths against their dotted references; the formation view shows the "
                  "shape that this scale hides.",
    "weights": "How the network's output weights grow from Θ(0) = 0 while it learns.",
    "lumped": "Solid (true) against dashed (the controller's model) per surface, colour = quad: "
              "where the two meet, the model has the lumped term right (R12).",
    "surfaces": "The surfaces reach zero in the transient; the zoom and the log-scale V show "
                "what remains{window}.",
    "lyapunov": "V of eq. 16 on a log scale: its fall is the reaching phase, the labelled floor "
                "is numerical zero.",
    "formation": "Top-down, the quads at a few instants against the dashed design polygon: how "
                 "far the formation shrinks and how close the quads come to the safety line.",
    "tension": "Tensions against the static value and cable angles against α^d; the shaded "
               "intervals are slack cables.",
    "payload_error": "The payload's distance from its design position under the formation.",
}
COMPARISON_CAPTIONS = {
    "position_error": "Which controller leaves which steady offset (right) after a similar "
                      "reaching phase (left).",
    "inputs": "The controllers' inputs side by side{window}.",
    "attitude_error": "The attitude errors of the controllers side by side.",
    "lyapunov": "How fast each controller's V falls, down to the labelled floor.",
    "tension": "The cable tensions under each controller against one another.",
}
MARKS = "; the paper's values are the labelled bands and lines"
WINDOW = "; the 0.2 s window shows the switching of the zero-order hold"


def figure_caption(name: str, *, sampled: bool = False, paper_values: bool = False,
                   comparison: bool = False) -> str:
    """The sentence for figure ``name`` (a run figure or, with ``comparison``, an overlay);
    ``sampled``: the figure has the switching window, ``paper_values``: it carries the paper's
    values. An unknown name gets a plain sentence naming it."""
    table = COMPARISON_CAPTIONS if comparison else RUN_CAPTIONS
    text = table.get(name, f"The figure '{name}'.")
    return text.format(marks=MARKS if paper_values else "", window=WINDOW if sampled else "")
