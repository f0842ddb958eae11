"""A/B throughput: the working tree against a git revision, measured in one run.

Usage::

    python benchmarks/bench_ab.py --base HEAD~1                 # 7 rounds of the 120 s paper runs
    python benchmarks/bench_ab.py --base main --quick           # 3 rounds, a smoke run
    python benchmarks/bench_ab.py --base v0.1 --keep-venv .venv-ab --batch

On a machine whose speed drifts from minute to minute, only ratios measured side by side mean
anything. So the revision ``--base`` is installed into a temporary virtual environment (``git
archive`` + ``pip install``; ``--keep-venv DIR`` keeps or reuses it) and the working tree runs
with this interpreter and ``PYTHONPATH=TREE/src``. Every measurement is a fresh process
(``_ab_worker.py``: one warm run, one timed run) and the two sides never share one, nor a numba
cache. Each round runs every scenario on both sides, the side that goes first alternating round
by round; one untimed warm-up per side and scenario compiles the kernels first.

Reported per scenario: best and median quad-seconds per wall-second of each side, their ratios
tree/base, and the median over rounds of the paired ratio tree time / base time. ``--batch``
adds the 2-thread speed-up of the tree's ``simulate_batch``. Writes
``benchmarks/results/ab-<timestamp>.md`` and ``.json``. Exit status 3 if a side fails to import
or to run (its stderr is printed), 2 if the base cannot be installed.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
WORKER = Path(__file__).resolve().parent / "_ab_worker.py"
RESULTS = REPO / "benchmarks" / "results"
SCENARIOS = "paper-smc-known,paper-smc-unknown,paper-nsmc"
BATCH_SCENARIO, BATCH_COPIES, BATCH_T_FINAL = "paper-smc-unknown", 8, 20.0
MARKER = "bench-ab-revision"  # file in a kept venv: the revision installed there
SETUP_FAILED, SIDE_FAILED, NO_BATCH = 2, 3, 4


@dataclass
class Side:
    name: str  # "base" or "tree"
    python: str
    env: dict[str, str]
    info: dict = field(default_factory=dict)


class SideError(Exception):
    """A worker of one side exited with an error."""

    def __init__(self, side: Side, what: str, returncode: int, stderr: str):
        super().__init__(f"{side.name}: {what}")
        self.side, self.what, self.returncode, self.stderr = side, what, returncode, stderr


class SetupError(Exception):
    """The base revision could not be resolved or installed."""


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="HEAD", help="git revision to compare against")
    ap.add_argument("--rounds", type=int, default=None, help="rounds (default 7, --quick 3)")
    ap.add_argument("--quick", action="store_true", help="3 rounds: a smoke run")
    ap.add_argument("--scenarios", default=SCENARIOS, help="comma-separated scenario ids")
    ap.add_argument("--t-final", type=float, default=120.0, help="simulated seconds per run")
    ap.add_argument("--keep-venv", type=Path, default=None, metavar="DIR",
                    help="install the base into DIR and keep it; reuse DIR if it works")
    ap.add_argument("--tree", type=Path, default=REPO,
                    help="tree measured against the base (its src/ goes on PYTHONPATH)")
    ap.add_argument("--batch", action="store_true",
                    help="also the tree's simulate_batch speed-up, 2 threads over 1")
    args = ap.parse_args(argv)
    args.rounds = args.rounds or (3 if args.quick else 7)
    args.scenarios = [s.strip() for s in args.scenarios.split(",") if s.strip()]
    args.tree = args.tree.resolve()
    return args


def run(cmd: list, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)


def git(*args: str, cwd: Path = REPO) -> str:
    proc = run(["git", "-C", cwd, *args])
    if proc.returncode:
        raise SetupError(f"git {' '.join(args)} failed:\n{proc.stderr.strip()}")
    return proc.stdout.strip()


def side_env(cache: Path, threads: int, pythonpath: Path | None = None) -> dict[str, str]:
    """The environment of one side's workers: its own numba cache, and PYTHONPATH only for the
    tree (an inherited one is dropped on the base side)."""
    env = dict(os.environ)
    inherited = env.pop("PYTHONPATH", "")
    if pythonpath is not None:
        env["PYTHONPATH"] = os.pathsep.join(p for p in (str(pythonpath), inherited) if p)
    env["NUMBA_CACHE_DIR"] = str(cache)
    env["NUMBA_NUM_THREADS"] = str(threads)
    return env


def worker(side: Side, *args, cwd: Path) -> dict:
    """Run one worker of ``side`` and return the JSON it prints."""
    proc = run([side.python, WORKER, *args], env=side.env, cwd=cwd)
    if proc.returncode:
        raise SideError(side, " ".join(str(a) for a in args), proc.returncode, proc.stderr)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def imports(python: Path, env: dict[str, str], cwd: Path) -> bool:
    return run([python, "-c", "import quadpayload"], env=env, cwd=cwd).returncode == 0


def install_base(rev: str, venv: Path, work: Path) -> None:
    """``git archive`` the revision into ``work/src`` and pip-install it (not editable) into the
    venv ``venv``, creating it if needed; the pip log goes to ``work/pip.log``."""
    src, log = work / "src", work / "pip.log"
    src.mkdir()
    git("archive", "--output", str(work / "src.tar"), rev)
    steps = [["tar", "-xf", work / "src.tar", "-C", src],
             [sys.executable, "-m", "venv", venv],
             [venv / "bin" / "python", "-m", "pip", "uninstall", "--yes", "quadpayload"],
             [venv / "bin" / "python", "-m", "pip", "install", src]]
    with log.open("w") as fh:
        for cmd in steps:
            fh.write(f"$ {shlex.join(str(c) for c in cmd)}\n")
            fh.flush()
            rc = subprocess.run([str(c) for c in cmd], stdout=fh, stderr=subprocess.STDOUT,
                                check=False).returncode
            if rc and "uninstall" not in cmd:  # nothing to uninstall in a new venv
                tail = "".join(log.read_text().splitlines(keepends=True)[-20:])
                raise SetupError(f"{shlex.join(str(c) for c in cmd)} exited with {rc}; "
                                 f"end of its log:\n{tail}")
    (venv / MARKER).write_text(rev + "\n")


def base_venv(args, rev: str, work: Path, env: dict[str, str]) -> tuple[Path, str]:
    """The base side's interpreter, installing the revision when needed, and a note on how it
    was obtained."""
    venv = args.keep_venv.resolve() if args.keep_venv else work / "venv"
    python = venv / "bin" / "python"
    if args.keep_venv and python.exists() and imports(python, env, work):
        marker = venv / MARKER
        installed = marker.read_text().strip() if marker.exists() else None
        if installed == rev:
            return python, f"reused {venv} (installed there for this revision)"
        if installed is None:
            return python, (f"reused {venv} AS IS: not installed by bench_ab, so its revision is "
                            "unknown; check that it holds the base")
        print(f"{venv} holds {installed}, not {rev}: reinstalling", flush=True)
    print(f"installing {rev} into {venv} (log: {work / 'pip.log'}) ...", flush=True)
    t0 = time.perf_counter()
    install_base(rev, venv, work)
    return python, f"installed into {venv} in {time.perf_counter() - t0:.0f} s"


def tree_state(tree: Path) -> str:
    """HEAD of the tree's repository and whether its src/ has uncommitted changes."""
    try:
        head = git("rev-parse", "HEAD", cwd=tree)
        dirty = bool(git("status", "--porcelain", "--", "src", cwd=tree))
    except SetupError:
        return "not a git checkout"
    return f"HEAD {head}" + (" + uncommitted changes in src/" if dirty else ", src/ clean")


def measure(sides: list[Side], scenarios: list[str], t_final: float, rounds: int,
            cwd: Path) -> tuple[list[dict], dict]:
    """Warm each side on each scenario, then ``rounds`` rounds of timed runs, the side that goes
    first alternating round by round. Returns the timed rows and the warm-up wall times."""
    warmup = {}
    for sid in scenarios:
        for side in sides:
            t0 = time.perf_counter()
            worker(side, "simulate", sid, t_final, cwd=cwd)
            warmup[f"{side.name} {sid}"] = time.perf_counter() - t0
            print(f"warm-up {side.name:4s} {sid:20s} {warmup[f'{side.name} {sid}']:6.1f} s "
                  "(process incl. compile)", flush=True)
    rows = []
    for r in range(rounds):
        order = sides if r % 2 == 0 else sides[::-1]
        for sid in scenarios:
            line = []
            for side in order:
                m = worker(side, "simulate", sid, t_final, cwd=cwd)
                m.update(round=r, side=side.name, quad_s_per_s=m["n"] * m["sim_s"] / m["wall_s"],
                         load_1min=os.getloadavg()[0])
                rows.append(m)
                line.append(f"{side.name} {m['quad_s_per_s']:7,.0f}")
            print(f"round {r + 1}/{rounds} {sid:20s} " + "  ".join(line)
                  + f"  quad-s/s  (load {os.getloadavg()[0]:.2f})", flush=True)
    return rows, warmup


def summarize(rows: list[dict], scenarios: list[str]) -> dict[str, dict]:
    """Per scenario: best and median quad-s/s of each side, their ratios tree/base, and the
    median of the paired per-round ratios tree wall time / base wall time."""
    out = {}
    for sid in scenarios:
        speed = {side: [r["quad_s_per_s"] for r in rows if r["scenario"] == sid
                        and r["side"] == side] for side in ("base", "tree")}
        wall = {(r["side"], r["round"]): r["wall_s"] for r in rows if r["scenario"] == sid}
        paired = [wall["tree", k] / wall["base", k] for (side, k) in wall if side == "base"]
        best = {s: max(v) for s, v in speed.items()}
        median = {s: statistics.median(v) for s, v in speed.items()}
        out[sid] = {"base_best": best["base"], "base_median": median["base"],
                    "tree_best": best["tree"], "tree_median": median["tree"],
                    "ratio_best": best["tree"] / best["base"],
                    "ratio_median": median["tree"] / median["base"],
                    "paired_time_ratio_median": statistics.median(paired),
                    "paired_time_ratios": paired,
                    "statuses": sorted({str(r["status"]) for r in rows if r["scenario"] == sid})}
    return out


def measure_batch(tree: Side, rounds: int, cwd: Path) -> dict:
    """The tree's ``simulate_batch`` on 1 and 2 threads, alternating, best and median of the
    rounds. Any failure is reported in the result, not raised."""
    side = Side("tree", tree.python, {**tree.env, "NUMBA_NUM_THREADS": "2"})
    args = (BATCH_SCENARIO, BATCH_T_FINAL, BATCH_COPIES)
    walls: dict[int, list[float]] = {1: [], 2: []}
    cpu: dict[int, list[float]] = {1: [], 2: []}
    try:
        for threads in walls:  # warm-up: compile or load the parallel kernel
            worker(side, "batch", *args, threads, cwd=cwd)
        for r in range(rounds):
            for threads in (1, 2) if r % 2 == 0 else (2, 1):
                m = worker(side, "batch", *args, threads, cwd=cwd)
                walls[threads].append(m["wall_s"])
                cpu[threads].append(m["cpu_s_per_wall_s"])
            print(f"batch round {r + 1}/{rounds}: 1 thread {walls[1][-1]:.3f} s, "
                  f"2 threads {walls[2][-1]:.3f} s (cpu {cpu[2][-1]:.2f} s/s)", flush=True)
    except SideError as exc:
        why = "simulate_batch is not importable" if exc.returncode == NO_BATCH else "failed"
        print(f"batch: {why}; skipped\n{exc.stderr.strip()}", flush=True)
        last = (exc.stderr.strip().splitlines() or [""])[-1]
        return {"error": f"{why}: {last}"}
    best = {t: min(w) for t, w in walls.items()}
    median = {t: statistics.median(w) for t, w in walls.items()}
    return {"scenario": BATCH_SCENARIO, "copies": BATCH_COPIES, "t_final_s": BATCH_T_FINAL,
            "wall_s": walls, "cpu_s_per_wall_s": cpu, "best_s": best, "median_s": median,
            "cpu_2_threads_median": statistics.median(cpu[2]),
            "speedup_best": best[1] / best[2], "speedup_median": median[1] / median[2]}


def report(meta: dict, summary: dict, batch: dict | None) -> str:
    """The Markdown report: header, one table row per scenario, the batch line."""
    lines = ["# A/B benchmark: working tree vs base", "",
             f"- command: `{meta['command']}`",
             f"- base: `{meta['base_rev']}` = {meta['base_hash']}; {meta['base_venv']}",
             f"- base python: {meta['base']['python_path']} (python {meta['base']['python']}, "
             f"numba {meta['base']['numba']}, numpy {meta['base']['numpy']})",
             f"- base quadpayload: {meta['base']['quadpayload']}",
             f"- tree: {meta['tree_path']} ({meta['tree_state']})",
             f"- tree python: {meta['tree']['python_path']} (python {meta['tree']['python']}, "
             f"numba {meta['tree']['numba']}, numpy {meta['tree']['numpy']})",
             f"- tree quadpayload: {meta['tree']['quadpayload']}",
             f"- rounds: {meta['rounds']} of {meta['t_final']:g} s runs, first side alternating; "
             f"{meta['cpus']} CPUs; 1-min load average {meta['load_start']:.2f} at start, "
             f"{meta['load_end']:.2f} at end; started {meta['started']}", "",
             "| scenario | base best | base median | tree best | tree median | tree/base best "
             "| tree/base median | paired tree/base time, median |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for sid, s in summary.items():
        lines.append(f"| {sid} | {s['base_best']:,.0f} | {s['base_median']:,.0f} "
                     f"| {s['tree_best']:,.0f} | {s['tree_median']:,.0f} | {s['ratio_best']:.3f} "
                     f"| {s['ratio_median']:.3f} | {s['paired_time_ratio_median']:.3f} |")
    lines += ["", "Speeds in simulated quad-seconds per wall-second (one thread); tree/base > 1: "
              "the tree is faster. Paired: the tree's wall time over the base's in the same round "
              "(< 1: the tree is faster)."]
    odd = {sid: s["statuses"] for sid, s in summary.items() if len(s["statuses"]) > 1}
    if odd:
        lines.append(f"Run statuses differ between the sides: {odd}")
    if batch is not None:
        lines.append("")
        if "error" in batch:
            lines.append(f"Batch (tree): {batch['error']}")
        else:
            lines.append(f"Batch (tree): simulate_batch, {batch['copies']} copies of "
                         f"{batch['scenario']} at {batch['t_final_s']:g} s, speed-up 2 threads / "
                         f"1 thread: {batch['speedup_best']:.2f}x best "
                         f"({batch['best_s'][1]:.3f} s / {batch['best_s'][2]:.3f} s), "
                         f"{batch['speedup_median']:.2f}x median; the 2-thread runs got "
                         f"{batch['cpu_2_threads_median']:.2f} CPU s per wall s (median; "
                         "about 2 when the second core is free)")
    return "\n".join(lines) + "\n"


def write_results(text: str, data: dict) -> Path:
    RESULTS.mkdir(parents=True, exist_ok=True)
    stem = RESULTS / f"ab-{time.strftime('%Y%m%d-%H%M%S')}"
    stem.with_suffix(".md").write_text(text)
    stem.with_suffix(".json").write_text(json.dumps(data, indent=2) + "\n")
    return stem


def side_failed(exc: SideError) -> int:
    print(f"\nerror: the {exc.side.name} side failed ({exc.what}), exit status {exc.returncode}"
          f"\n  python: {exc.side.python}\n  PYTHONPATH: {exc.side.env.get('PYTHONPATH', '')}"
          f"\n--- {exc.side.name} stderr ---\n{exc.stderr.rstrip()}\n--- end ---",
          file=sys.stderr)
    return SIDE_FAILED


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    load_start, started = os.getloadavg()[0], time.strftime("%Y-%m-%d %H:%M:%S")
    with tempfile.TemporaryDirectory(prefix="bench-ab-") as tmp:
        work = Path(tmp)
        base_env = side_env(work / "cache-base", 1)
        tree = Side("tree", sys.executable, side_env(work / "cache-tree", 1, args.tree / "src"))
        try:
            rev = git("rev-parse", "--verify", f"{args.base}^{{commit}}")
            python, how = base_venv(args, rev, work, base_env)
            print(f"base: {how}", flush=True)
        except SetupError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return SETUP_FAILED
        sides = [Side("base", str(python), base_env), tree]
        try:
            for side in sides:  # import check; prints where each side's package comes from
                side.info = worker(side, "info", cwd=work)
                print(f"{side.name}: quadpayload from {side.info['quadpayload']}", flush=True)
            if not Path(tree.info["quadpayload"]).is_relative_to(args.tree / "src"):
                raise SideError(tree, "import check", 0, f"quadpayload came from "
                                f"{tree.info['quadpayload']}, not from {args.tree / 'src'}")
            rows, warmup = measure(sides, args.scenarios, args.t_final, args.rounds, work)
        except SideError as exc:
            return side_failed(exc)
        batch = measure_batch(tree, args.rounds, work) if args.batch else None
    summary = summarize(rows, args.scenarios)
    meta = {"command": shlex.join(sys.orig_argv), "base_rev": args.base, "base_hash": rev,
            "base_venv": how, "tree_path": str(args.tree), "tree_state": tree_state(args.tree),
            "base": {**sides[0].info, "python_path": sides[0].python},
            "tree": {**tree.info, "python_path": tree.python},
            "rounds": args.rounds, "t_final": args.t_final, "scenarios": args.scenarios,
            "cpus": os.cpu_count(), "load_start": load_start, "load_end": os.getloadavg()[0],
            "started": started, "warmup_s": warmup}
    text = report(meta, summary, batch)
    stem = write_results(text, {"meta": meta, "summary": summary, "batch": batch, "rows": rows})
    print("\n" + text)
    print(f"written {stem}.md and {stem}.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
