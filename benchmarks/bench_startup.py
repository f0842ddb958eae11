"""Start-up time of the command line and of ``import quadpayload``, as whole processes.

Usage::

    python benchmarks/bench_startup.py               # best of 7 of each command
    python benchmarks/bench_startup.py --repeat 15 --json out.json
    python benchmarks/bench_startup.py --no-run      # skip the (warm) simulation

Each command runs ``--repeat`` times in a fresh process (wall clock around ``subprocess.run``,
output discarded); the table shows the best and the median, in ms. The ``quadpayload`` console
script beside this interpreter is used (``python -m quadpayload`` where there is none). The
simulation (``run paper-nsmc --set sim.t_final=0.01``) is warm: one untimed run first fills the
numba cache, so its time is imports, loading the cached kernels, a 10-step run and writing
result.nc + metrics.json. ``python -c pass`` is the interpreter's own start-up, for reference.
The load average is printed, since it matters on a shared machine.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def cli_command() -> list[str]:
    script = Path(sys.executable).parent / "quadpayload"
    if script.is_file():
        return [str(script)]
    found = shutil.which("quadpayload")
    return [found] if found else [sys.executable, "-m", "quadpayload"]


def time_process(argv: list[str], repeat: int) -> list[float]:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        proc = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True, timeout=600)
        times.append(time.perf_counter() - start)
        if proc.returncode != 0:
            raise SystemExit(f"{' '.join(argv)} failed ({proc.returncode}): {proc.stderr}")
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="processes per command (7)")
    parser.add_argument("--no-run", action="store_true", help="skip the warm simulation")
    parser.add_argument("--json", type=Path, default=None, help="also write the times here")
    args = parser.parse_args()

    cli = cli_command()
    py = [sys.executable]
    cases = [("python -c pass", py + ["-c", "pass"]),
             ("python -c 'import quadpayload'", py + ["-c", "import quadpayload"]),
             ("quadpayload --help", cli + ["--help"]),
             ("quadpayload scenarios", cli + ["scenarios"]),
             ("quadpayload show paper-nsmc", cli + ["show", "paper-nsmc"])]
    with tempfile.TemporaryDirectory(prefix="bench_startup_") as tmp:
        if not args.no_run:
            run = cli + ["run", "paper-nsmc", "--set", "sim.t_final=0.01", "--out", tmp,
                         "--quiet"]
            time_process(run, 1)  # compiles the kernels into numba's cache if needed
            cases.append(("quadpayload run paper-nsmc --set sim.t_final=0.01 (warm)", run))
        results = {name: time_process(argv, args.repeat) for name, argv in cases}

    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"{sys.version.split()[0]} on {os.cpu_count()} cores, load average "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; best and median of {args.repeat}\n")
    width = max(len(name) for name in results) + 2
    print(f"| {'command':<{width}} | best ms | median ms |")
    print(f"|{'-' * (width + 2)}|--------:|----------:|")
    for name, times in results.items():
        print(f"| {'`' + name + '`':<{width}} | {min(times) * 1e3:7.0f} | "
              f"{statistics.median(times) * 1e3:9.0f} |")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"repeat": args.repeat, "loadavg": list(load),
                                         "python": sys.version, "times_s": results}, indent=1))


if __name__ == "__main__":
    main()
