"""The paper's section-4 claims (errata, paper claims), one
:class:`~quadpayload.study.verdicts.Claim`
record each, and :func:`evaluate_claims`, which gives them their verdicts from the runs.

Each record names the runs it needs, the numbers it reads from them, the paper's values, the
tolerances and, per part, a small named rule and the reason it gives; how the parts become a
verdict is the record's ``verdict`` (:func:`~quadpayload.study.verdicts.all_parts` unless
stated). Adding a claim is adding a record to :data:`CLAIMS`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from quadpayload.study.records import RunRecord
from quadpayload.study.verdicts import (
    Claim,
    ClaimResult,
    Derive,
    Each,
    Facts,
    Part,
    Rule,
    Text,
    above,
    at_most,
    below,
    earlier_parts_hold,
    every_in_band,
    first_part_decides,
    judge,
    judge_stored,
    measure,
    near,
    near_relative,
    per_quad,
    quad_count,
    worst,
    worst_each,
)

CHATTER_TV = 100.0   # N/s: total variation per second above which an input chatters
NEAR_ZERO = 0.05     # m: a steady error this small counts as "about zero"

# the runs the claims read (ids of quadpayload.study.reproduce.study.study_runs)
KNOWN, UNKNOWN, NSMC = "paper-smc-known", "paper-smc-unknown", "paper-nsmc"
CABLE_KNOWN = "cable-smc-known"
CHATTER_KNOWN, CHATTER_UNKNOWN, CHATTER_NSMC = ("chatter-smc-known", "chatter-smc-unknown",
                                                "chatter-nsmc")


# --- rules of these claims alone ------------------------------------------------------------

def _y_pattern(f: Facts) -> bool:
    """Quad 1 within tol[y] of the paper's ~0, every other quad within tol[y] of its 0.5 m."""
    ey, tol = f["ey"], f.tol["y"]
    return (len(ey) > 1 and all(abs(e - f.paper["y_followers"]) <= tol for e in ey[1:])
            and abs(ey[0] - f.paper["y_leader"]) <= tol)


def _u4_matches(suffix: str) -> Rule:
    """The peak within tol[u4] of the paper's value and within tol[formula] of the formula."""
    def rule(f: Facts) -> bool:
        peak, paper, pred = f[f"peak_{suffix}"], f.paper[f"u4_{suffix}"], f[f"u4_formula_{suffix}"]
        return (abs(peak - paper) <= f.tol["u4"] * paper
                and abs(peak - pred) <= f.tol["formula"] * max(pred, 1e-9))
    return rule


def _z_removed(f: Facts) -> bool:
    """The NSMC's z error about zero and below the SMC's with unknown dynamics."""
    return f["ez_n"] <= f.tol["near_zero"] and f["ez_n"] < f["ez_u"]


# --- derivations from the runs' scenarios --------------------------------------------------------

def gain(name: str, run: str, which: str, index: int) -> Derive:
    """Gain ``which`` (eta, epsilon) of surface ``index`` of the run's controller."""
    def derive(records: Mapping[str, RunRecord]) -> dict[str, float]:
        return {name: records[run].scenario.controller.gain_vector(which)[index]}
    return derive


def hover_thrusts(run: str) -> Derive:
    """Hover thrust per quad on P1 (eq. 8 as printed) and on a physical plant, and the quad's
    weight, from the run's scenario."""
    def derive(records: Mapping[str, RunRecord]) -> dict[str, float]:
        from quadpayload.core.stages import get

        s = records[run].scenario
        return {"hover_p1": get("plant", "paper").hover_thrust(s),
                "hover_p2": get("plant", "cable").hover_thrust(s),
                "weight": s.quadrotor.mass * s.quadrotor.gravity}
    return derive


def u4_at_start(suffix: str, run: str) -> Derive:
    """u4(0) = (I_z / a41)(eta4 |s4(0)| + eps4) of the run and its ingredients."""
    def derive(records: Mapping[str, RunRecord]) -> dict[str, float]:
        rec = records[run]
        sc = rec.scenario
        c = sc.controller
        eta4 = c.gain_vector("eta")[3]
        eps4 = c.gain_vector("epsilon")[3] if c.kind == "smc_unknown" else 0.0
        a41 = c.surfaces.a41 if c.surfaces.a41 is not None else 2.0
        s40 = rec.extras.get("s4_0", [])
        s40 = max(abs(v) for v in s40) if s40 else float("nan")
        return {f"u4_formula_{suffix}": sc.quadrotor.iz / a41 * (eta4 * s40 + eps4),
                f"eta4_{suffix}": eta4, f"eps4_{suffix}": eps4, f"a41_{suffix}": a41,
                f"s40_{suffix}": s40, f"iz_{suffix}": sc.quadrotor.iz}
    return derive


def sampling_index(run: str) -> Derive:
    """T_s (eta + eps / kappa) of surface 2 of the run (0 in continuous time), its rate and
    gains: sat chatters once the index is about 1.5 or more."""
    def derive(records: Mapping[str, RunRecord]) -> dict[str, float]:
        sc = records[run].scenario
        ts = 1.0 / sc.sim.control_rate if sc.sim.control == "sampled" else 0.0
        eta = sc.controller.gain_vector("eta")[1]
        eps = sc.controller.gain_vector("epsilon")[1]
        return {"rate": float(sc.sim.control_rate), "eta": eta,
                "index": ts * (eta + eps / sc.controller.kappa)}
    return derive


# --- the claims ------------------------------------------------------------------------------

STEADY_ERRORS = Claim(
    id="smc-known-steady-errors",
    text="SMC known: steady x errors 0.84-1 m; y about 0.5 m for quads 2, 3 (quad 1 near 0)",
    paper="x 0.84-1 m; y ~0.5 m (quads 2, 3), ~0 (quad 1)",
    paper_values={"x_low": 0.84, "x_high": 1.0, "y_followers": 0.5, "y_leader": 0.0},
    tolerance={"x": 0.1, "y": 0.15},
    needs=(KNOWN,),
    reads=(per_quad("ex", KNOWN, "steady_error_m", "x"),
           per_quad("ey", KNOWN, "steady_error_m", "y"), quad_count("n_quads", KNOWN),
           worst_each("ex_others", (UNKNOWN, NSMC), "steady_error_m", "x")),
    ours=("|e_x| = {ex:.2f} m, |e_y| = {ey:.2f} m (quads 1..{n_quads})",
          Each("ex_others", "{run} {value:.2f} m", prefix="; worst |e_x| of ")),
    parts=(
        Part(every_in_band("ex", "x"),
             "x: in the band; drag needs a steady tilt, which surfaces with zero desired tilt "
             "turn into a position offset (errata)",
             "x: {ex:.2f} m, outside {paper_x_low:g}-{paper_x_high:g} m ± {tol_x:g} m"),
        Part(_y_pattern,
             "y: quads 2, 3 within {tol_y:g} m of {paper_y_followers:g} m, quad 1 near zero",
             "y: {ey:.2f} m, not ~{paper_y_leader:g}, {paper_y_followers:g}, "
             "{paper_y_followers:g} m (set by gains the paper does not give, R8)"),
    ),
    noted=(KNOWN,),
)

THRUST = Claim(
    id="smc-known-thrust",
    text="SMC known: u1 about 250 N at the start, settles at about 16 N",
    paper="peak ~250 N; steady ~16 N",
    paper_values={"peak_u1": 250.0, "steady_u1": 16.0},
    tolerance={"peak_u1": 0.2, "steady_u1": 2.0},   # relative; N
    needs=(CHATTER_KNOWN, KNOWN),
    reads=(worst("peak", CHATTER_KNOWN, "peak_abs_u", "u1"),
           worst("peak_default", KNOWN, "peak_abs_u", "u1"),
           worst("steady", KNOWN, "steady_mean_u", "u1"),
           worst("steady_cable", CABLE_KNOWN, "steady_mean_u", "u1")),
    derive=(gain("eta1_big", CHATTER_KNOWN, "eta", 0), gain("eta1", KNOWN, "eta", 0),
            hover_thrusts(KNOWN)),
    ours=("peak {peak:.0f} N with eta1 = {eta1_big:g} (chatter-smc-known), {peak_default:.1f} N "
          "with eta1 = {eta1:g}; mean over the last 20 s {steady:.2f} N on P1",
          Text(", {steady_cable:.2f} N on P2 (cable-smc-known)", needs=("steady_cable",))),
    parts=(
        Part(near_relative("peak", "peak_u1"),
             "peak: matches at the paper's gains (it grows with eta1, R9)",
             "peak: {peak:.0f} N, not {paper_peak_u1:g} N, even at the paper's gains (R9)"),
        Part(near("steady", "steady_u1"),
             "steady: the printed model (eq. 8) hovers at {hover_p1:.2f} N a quad, below its "
             "own weight {weight:.2f} N; carrying the payload takes {hover_p2:.2f} N; neither "
             "is {paper_steady_u1:g} N"),
    ),
    noted=(KNOWN, CHATTER_KNOWN),
)

_U4_FORMULA = (
    "both are the yaw law at t = 0 ({u4_formula_known:.1f} and {u4_formula_unknown:.1f} N m), "
    "which fixes the paper's eta4 = {eta4_unknown:g}, eps4 = {eps4_unknown:g} (R9)")

YAW_TORQUE = Claim(
    id="u4-peaks",
    text="u4 about 55 (SMC known) and about 110 (SMC unknown)",
    paper="~55 N m; ~110 N m",
    paper_values={"u4_known": 55.0, "u4_unknown": 110.0},
    tolerance={"u4": 0.1, "formula": 0.01},   # relative, to the paper and to the formula
    needs=(CHATTER_KNOWN, CHATTER_UNKNOWN),
    reads=(worst("peak_known", CHATTER_KNOWN, "peak_abs_u", "u4"),
           worst("peak_unknown", CHATTER_UNKNOWN, "peak_abs_u", "u4"),
           worst_each("u4_default", (KNOWN, UNKNOWN), "peak_abs_u", "u4")),
    derive=(u4_at_start("known", CHATTER_KNOWN), u4_at_start("unknown", CHATTER_UNKNOWN)),
    ours=("peak u4 {peak_known:.1f} and {peak_unknown:.1f} N m with eta4 = eps4 = "
          "{eta4_unknown:g} (100 Hz runs; the value is the t = 0 peak, u4 then decays to ~0)",
          Each("u4_default", "; {run}: {value:.2f}", sep="")),
    parts=(
        Part(_u4_matches("known"), ""),
        Part(_u4_matches("unknown"), ""),
        Part(earlier_parts_hold, _U4_FORMULA,
             "the peaks match neither the paper nor the yaw law at t = 0 ({u4_formula_known:.1f} "
             "and {u4_formula_unknown:.1f} N m)", counts=False),
    ),
    noted=(CHATTER_KNOWN, CHATTER_UNKNOWN),
)

CHATTERING = Claim(
    id="smc-unknown-chattering",
    text="SMC unknown: heavy chattering in u1..u3 (NSMC: chattering removed)",
    paper="heavy chattering",
    tolerance={"chatter_tv": CHATTER_TV},
    needs=(UNKNOWN, CHATTER_UNKNOWN),
    reads=(worst("tv_c", UNKNOWN, "chattering_tv_per_s", "u1", "u2", "u3"),
           worst("tv_s", CHATTER_UNKNOWN, "chattering_tv_per_s", "u1", "u2", "u3"),
           worst("peak_s", CHATTER_UNKNOWN, "peak_abs_u", "u1", "u2", "u3"),
           worst("tv_n", CHATTER_NSMC, "chattering_tv_per_s", "u1", "u2", "u3")),
    derive=(sampling_index(CHATTER_UNKNOWN),),
    ours=("continuous time (paper-smc-unknown, sat): TV of u1..u3 {tv_c:.3g} N/s; {rate:g} Hz "
          "zero-order hold, eta = eps = {eta:g} (chatter-smc-unknown): TV {tv_s:.3g} N/s, "
          "peaks {peak_s:.0f} N",
          Text("; NSMC at the same rate (chatter-nsmc): TV {tv_n:.3g} N/s", needs=("tv_n",))),
    parts=(
        Part(above("tv_c", "chatter_tv"), "chatters in continuous time",
             "none in continuous time, where sat is linear feedback inside its boundary layer"),
        Part(above("tv_s", "chatter_tv"),
             "it appears at {rate:g} Hz sampling (switching gain per sample {index:.2f}; sat "
             "chatters from about 1.5)",
             "none at {rate:g} Hz sampling either (switching gain per sample {index:.2f})"),
        Part(at_most("tv_n", "chatter_tv"),
             "the NSMC stays smooth as it has no switching term (Remark 4.2)",
             "the NSMC chatters too at this rate", counts=False, needs=("tv_n",)),
        Part(None, "chattering: u varies by more than {tol_chatter_tv:g} N/s after 20 s",
             counts=False),
    ),
    verdict=first_part_decides,
    noted=(UNKNOWN, CHATTER_UNKNOWN),
)

NSMC_LEARNS = Claim(
    id="nsmc-errors-thrust-chattering",
    text="NSMC: errors go to near zero, u1 < 40 N, chattering gone once learned",
    paper="errors -> ~0; u1 < 40 N; no chattering after learning",
    paper_values={"u1_peak": 40.0},
    tolerance={"near_zero": NEAR_ZERO, "chatter_tv": CHATTER_TV},
    needs=(NSMC, UNKNOWN),
    reads=(worst("ez_n", NSMC, "steady_error_m", "z"),
           worst("ez_u", UNKNOWN, "steady_error_m", "z"),
           worst("ex_n", NSMC, "steady_error_m", "x"),
           worst("ey_n", NSMC, "steady_error_m", "y"),
           worst("u1", NSMC, "peak_abs_u", "u1"),
           worst("tv_n", NSMC, "chattering_tv_per_s", "u1", "u2", "u3"),
           worst("tv_100", CHATTER_NSMC, "chattering_tv_per_s", "u1", "u2", "u3")),
    derive=(gain("eta1", NSMC, "eta", 0),),
    ours=("steady |e_z| {ez_n:.3f} m (SMC unknown {ez_u:.3f} m); |e_x| {ex_n:.2f} m, |e_y| "
          "{ey_n:.2f} m; peak u1 {u1:.1f} N at eta1 = {eta1:g}; TV of u1..u3 {tv_n:.3g} N/s",
          Text(" ({tv_100:.3g} N/s at 100 Hz, eta = 50)", needs=("tv_100",))),
    parts=(
        Part(_z_removed, "z: about zero (SMC unknown: {ez_u:.3f} m)",
             "z: {ez_n:.3f} m, not near zero"),
        Part(at_most("ex_n", "ey_n", "near_zero"), "x, y: near zero",
             "x, y: {ex_n:.2f} and {ey_n:.2f} m stay, the structural offset (errata) that no "
             "estimator removes"),
        Part(below("u1", "u1_peak"),
             "u1: peak {u1:.1f} N, below {paper_u1_peak:g} N at eta1 = {eta1:g} (it grows "
             "with eta1, R9)",
             "u1: peak {u1:.1f} N, not below {paper_u1_peak:g} N at eta1 = {eta1:g} (it "
             "grows with eta1, R9)"),
        Part(at_most("tv_n", "chatter_tv"),
             "no chattering, as before learning: there is no switching term",
             "its inputs chatter"),
    ),
    noted=(NSMC,),
)

# errata, paper claims, in its order
CLAIMS: tuple[Claim, ...] = (STEADY_ERRORS, THRUST, YAW_TORQUE, CHATTERING, NSMC_LEARNS)


def evaluate_claims(records: Mapping[str, RunRecord],
                    claims: Sequence[Claim] = CLAIMS) -> list[ClaimResult]:
    """One row per claim, from the runs' metrics (``records`` by run id). A claim whose runs
    are missing is "not evaluated" (never silently passed)."""
    return [judge(c, measure(c, records)) for c in claims]


def judge_stored_claims(text: str, claims: Sequence[Claim] = CLAIMS) -> list[ClaimResult]:
    """The claims judged by the current rules from a study's ``claims.json``."""
    return judge_stored(claims, text)
