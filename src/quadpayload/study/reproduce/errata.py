"""The paper's errata, once: every resolution of docs/errata.md (R-ids) with what the paper prints,
what the code does instead and the switch back to the print, the typos fixed without an id,
and, for each printed choice the study runs (``reproduce --literal``), the run, its override
and the outcome docs/errata.md expects of it.

The report's tables, the paper-literal runs of :mod:`quadpayload.study.reproduce.study` and the
table in ``docs/conventions.md`` (between ``<!-- errata:start -->`` and
``<!-- errata:end -->``) are all drawn from :data:`ERRATA` and :data:`TYPOS`;
``python -m quadpayload.study.reproduce.errata [--check] [DOCS]`` rewrites (or checks) the
docs' block.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class LiteralRun:
    """A paper-literal run: the resolved ``paper-nsmc`` with ``override`` switching one choice
    back to the print, and the outcome docs/errata.md expects of it."""

    run_id: str
    override: Mapping[str, Any]
    expected: str
    diverges: bool | None = None   # whether the errata expect a divergence (None: silent)


@dataclass(frozen=True)
class Erratum:
    """One resolution of docs/errata.md: what the paper prints, what the code does instead, and how
    to
    switch back (``switch``: keys that change it; a literal run's override when left empty)."""

    id: str
    printed: str
    resolution: str
    switch: str = ""
    literal: LiteralRun | None = None

    @property
    def switch_text(self) -> str:
        if self.switch:
            return self.switch
        if self.literal is not None:
            return ", ".join(f"`{k}: {v}`" for k, v in self.literal.override.items())
        return "—"


ERRATA: tuple[Erratum, ...] = (
    Erratum("R0a", "eq. 5 mixes degrees into a radian formula",
            "β_i = β_L + 2π(i−1)/N in radians"),
    Erratum("R0b", "eq. 6: x_P = x_L + L_xy cos β_L, y_P = y_L + L_xy sin β_L (a sign typo)",
            "x_P = x_L − L_xy cos β_L, y_P = y_L − L_xy sin β_L: only this gives the paper's "
            "own section-4 trajectories"),
    Erratum("R1", "\"Z_id(0) = K\"", "a constant altitude set-point z_d = 8 m"),
    Erratum("R2", "ÿ of eq. 1 with + sin φ cos ψ: not a rotation, singular at ψ = π/4",
            "− sin φ cos ψ (a ZYX rotation)",
            literal=LiteralRun("literal-y-sign-r2", {"plant.y_sign": "paper"},
                            "the printed thrust direction is not a unit vector; singular at "
                            "psi = pi/4")),
    Erratum("R3", "Ω_r undefined",
            "Ω_r = 0 (the paper says gyroscopic effects cancel)",
            "`plant.omega_r: rotors` (from the rotor speeds)"),
    Erratum("R4", "α_j, β_j in eq. 8 undefined", "the design constants α^d, β_j^d"),
    Erratum("R5", "force mapping of eq. 8: u2 → F_x, u3 → F_y",
            "F_x takes the input of the channel that controls x (u3 under R7), F_y that of y "
            "(u2)",
            literal=LiteralRun("literal-force-mapping-r5", {"plant.force_mapping": "literal"},
                            "completes: u2, u3 are rotor-force differences that vanish in "
                            "steady flight, so the printed mapping changes the transient only",
                            False)),
    Erratum("R6", "eq. 8 with the neighbours' current inputs: an algebraic loop",
            "the known-dynamics SMC solves the loop exactly at every evaluation"),
    Erratum("R7", "channel pairing of eq. 10: s2 ↔ (x, φ, u2), s3 ↔ (y, θ, u3): zero hover "
                  "couplings at ψ = 0, no stabilising gains",
            "s2 ↔ (y, φ, u2), s3 ↔ (x, θ, u3)",
            literal=LiteralRun("literal-pairing-r7", {"controller.pairing": "paper"},
                            "no gains make the printed pairing's zero dynamics Hurwitz; it "
                            "must fail visibly", True)),
    Erratum("R8", "a21..a24, a31..a34 missing",
            "a triple pole at −λ, λ = 0.7: a3 = 1, a4 = 3λ, a1 = 3λ²/k, a2 = λ³/k, "
            "k = g cos ψ_d (signed by s_y in y)",
            "`controller.lambda`, `controller.surfaces.aXY`"),
    Erratum("R9", "η, ε missing",
            "η = ε = 5 (`default`, a fair comparison) or 50 (`paper-magnitudes`, which "
            "reproduces the paper's input peaks u4 ≈ 55 / 110)",
            "`controller.gains`, `controller.eta`, `controller.epsilon`"),
    Erratum("R12", "the network is underspecified",
            "one network per quad, 6 outputs f̂ = Θ̂ᵀ tanh(Hᵀϖ), H fixed U(−1, 1) from the "
            "seed, h = 20, Θ̂(0) = 0, scaled error-based inputs; only the lumped term per "
            "surface is identifiable",
            "`controller.hidden_units`, `controller.input_scale`, `sim.seed`"),
    Erratum("R13", "control law (26) divided by a11, a21 + a23, …, no input gains g "
                   "(dimensionally wrong)",
            "the nominal input gains g1, g3, g5, g6 and a41 restored, no switching term",
            literal=LiteralRun("literal-control-law-r13", {"controller.control_law": "paper"},
                            "the printed law divides by a11, a21 + a23, ... (dimensionally "
                            "wrong, the proof assumes g = 1): it diverges", True)),
    Erratum("R14", "the \"+\" sign of the adaptation law (27)",
            "the Lyapunov-consistent sign (the printed one diverges within about a second): "
            "dΘ̂_k/dt = γ(−a_k s σ − k_n Θ̂_k), γ = 1, k_n = 0.01",
            literal=LiteralRun("literal-adaptation-r14", {"controller.adaptation_sign": "paper"},
                            "the printed + sign diverges within about a second", True)),
)

# typos fixed without an id
TYPOS: tuple[str, ...] = (
    "eq. 14: the printed + g u is − g u (otherwise eq. 15 does not follow).",
    "eqs. 15, 19 and 26: a41 restored before (ψ̈_d − f6) in u4; in eq. 19 z̈_d for ż_d in u1 "
    "and ẋ_d for ẍ_d in u2.",
    "eq. 11 omits F_ext from f2 and f4 although eq. 9 has it: the known-dynamics SMC "
    "includes it.",
    "the robustness condition of the SMC with unknown dynamics is ε_k > |lumped model error "
    "seen by s_k|, not the printed (21)–(22).",
)

BY_ID: dict[str, Erratum] = {e.id: e for e in ERRATA}
ERRATA_HEADER = ("id", "printed", "resolution (default)", "switch to the print")


def errata_rows(errata: Sequence[Erratum] = ERRATA) -> list[tuple[str, str, str, str]]:
    """The rows of the errata table (:data:`ERRATA_HEADER`)."""
    return [(e.id, e.printed, e.resolution, e.switch_text) for e in errata]


def docs_block() -> str:
    """The Markdown between the docs' errata markers: the table and the typos."""
    from quadpayload.study.document import BulletList, Paragraph, Table
    from quadpayload.study.render import markdown_blocks

    return markdown_blocks([Table(ERRATA_HEADER, errata_rows()),
                            Paragraph("Typos fixed without an id:"), BulletList(TYPOS)])


def main(argv: Sequence[str] | None = None) -> int:
    """Rewrite (or with ``--check`` only compare) the errata block of the docs."""
    from quadpayload.study.render import update_block

    p = argparse.ArgumentParser(prog="python -m quadpayload.study.reproduce.errata",
                                description="rewrite the errata block of docs/conventions.md "
                                            "from quadpayload.study.reproduce.errata")
    p.add_argument("docs", nargs="?", default="docs/conventions.md", type=Path)
    p.add_argument("--check", action="store_true",
                   help="only check that the block is current (exit 1 if not)")
    args = p.parse_args(argv)
    return update_block(args.docs, "errata", docs_block(), check=args.check)


if __name__ == "__main__":
    sys.exit(main())
