"""The command line, through ``cli.main([...])`` and through ``python -m quadpayload``: its
layout (one module per command), the commands, ``keys`` and the docs/keys.md it generates.

The first simulation in a fresh process compiles the numba kernels (cached on disk after)."""

from __future__ import annotations

import argparse
import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from quadpayload.cli import app as cli
from quadpayload.cli import arguments
from quadpayload.config.keys import scenario_keys, sections
from quadpayload.config.scenario import load_scenario, shipped_ids

DOCS = Path(__file__).resolve().parents[1] / "docs"
COMMANDS = ("run", "scenarios", "show", "reproduce", "plot", "export", "sweep", "study", "tune",
            "keys", "animate", "view")

AXES = {"x", "y", "z"}
INPUTS = {"u1", "u2", "u3", "u4"}


def test_scenarios_lists_the_shipped_ids(run_cli):
    code, out, err = run_cli("scenarios")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert [line.split()[0] for line in lines] == shipped_ids()
    # descriptions start in one column
    starts = {line.index(load_scenario(sid).description)
              for line, sid in zip(lines, shipped_ids(), strict=True)}
    assert len(starts) == 1


def test_python_m_quadpayload_scenarios():
    proc = subprocess.run([sys.executable, "-m", "quadpayload", "scenarios"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    for sid in shipped_ids():
        assert sid in proc.stdout


def test_show_prints_the_resolved_yaml(run_cli):
    code, out, err = run_cli("show", "paper-nsmc", "--set", "controller.k_n=0.05")
    assert code == 0 and err == ""
    assert "  k_n: 0.05" in out.splitlines()
    shown = yaml.safe_load(out)
    assert shown["controller"]["k_n"] == 0.05 and shown["controller"]["kind"] == "nsmc"
    assert shown["name"] == "paper-nsmc"


def test_run_writes_result_and_metrics(run_cli, tmp_path):
    out_dir = tmp_path / "run"
    code, out, err = run_cli("run", "paper-smc-known", "--out", str(out_dir),
                             "--set", "sim.t_final=0.5", "--quiet")
    assert code == 0, err
    assert (out_dir / "result.nc").is_file()
    metrics = json.loads((out_dir / "metrics.json").read_text())
    assert metrics["status"] == "completed"
    assert [q["quad"] for q in metrics["quads"]] == [1, 2, 3]
    for q in metrics["quads"]:
        for key in ("steady_error_m", "rms_error_m"):
            assert set(q[key]) == AXES
        for key in ("peak_abs_u", "steady_mean_u", "steady_mean_abs_u", "chattering_tv_per_s"):
            assert set(q[key]) == INPUTS
    # the summary: name, status, wall time, paths, one row of steady errors per quad
    assert "paper-smc-known" in out and "completed" in out and "wall time" in out
    assert str(out_dir / "result.nc") in out and str(out_dir / "metrics.json") in out
    rows = [line.split() for line in out.splitlines() if line.strip().startswith("quad ")]
    assert len(rows) == 3
    for row, q in zip(rows, metrics["quads"], strict=True):
        assert [float(v) for v in row[2:]] == pytest.approx(
            [q["steady_error_m"][a] for a in "xyz"], abs=1e-4)


def test_the_summary_of_many_quads_lists_the_worst_and_a_count():
    from quadpayload.cli.run import ALL_QUADS, WORST_QUADS, run_summary

    def summary(n: int) -> list[str]:
        quads = [{"quad": i + 1, "steady_error_m": {"x": 0.0, "y": 0.001 * i, "z": 0.0}}
                 for i in range(n)]
        quads[7]["steady_error_m"]["z"] = -5.0          # the worst, on z and negative
        text = run_summary("s", "completed", 1.0, 1.0, (Path("r.nc"), Path("m.json")),
                           {"quads": quads})
        return text.splitlines()

    few = [line for line in summary(ALL_QUADS) if line.strip().startswith("quad ")]
    assert len(few) == ALL_QUADS                         # every quad
    lines = summary(1000)
    rows = [line.split() for line in lines if line.strip().startswith("quad ")]
    assert [int(r[1]) for r in rows] == [8, *range(1000, 1001 - WORST_QUADS, -1)]
    assert lines[-1].strip().startswith(f"... {1000 - WORST_QUADS} more quads")


def test_bad_set_exits_2_with_one_line(run_cli, tmp_path, no_simulation):
    out_dir = tmp_path / "never"
    code, out, err = run_cli("run", "paper-smc-known", "--out", str(out_dir),
                             "--set", "formation.n=1", "--quiet")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("quadpayload: error: ")
    assert "formation.n" in err and "greater than or equal to 2" in err
    assert "Traceback" not in err
    assert not out_dir.exists()


def test_multi_line_scenario_error_is_joined(run_cli, no_simulation):
    code, _, err = run_cli("show", "paper-smc-known", "--set", "formation.n=1",
                           "--set", "sim.t_final=-1")
    assert code == 2 and err.count("\n") == 1
    assert "; formation.n:" in err and "; sim.t_final:" in err


@pytest.mark.parametrize("argv, reason", [
    (["run", "paper-smc-known"], "--out"),                       # missing option
    (["run", "--out", "x"], "SCENARIO"),                         # missing scenario
    (["run", "no-such-id", "--out", "x"], "not a shipped id"),
    (["show", "paper-nsmc", "--set", "controller.k_n"], "KEY=VALUE"),
    (["frobnicate"], "invalid choice"),
    ([], "choose a command"),
])
def test_bad_arguments_exit_2_with_one_line(run_cli, no_simulation, argv, reason):
    code, out, err = run_cli(*argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("quadpayload: error: ")
    assert reason in err


def test_out_that_is_a_file_is_refused_before_running(run_cli, tmp_path, no_simulation):
    target = tmp_path / "taken"
    target.write_text("")
    code, _, err = run_cli("run", "paper-smc-known", "--out", str(target), "--quiet")
    assert code == 2 and err.startswith("quadpayload: error: --out")


def test_help_returns_0(run_cli):
    code, out, _ = run_cli("run", "--help")
    assert code == 0 and "--set KEY=VALUE" in out


def test_divergent_run_exits_1_and_still_writes(run_cli, tmp_path):
    # R14's printed adaptation sign drives the NSMC unstable within seconds
    out_dir = tmp_path / "diverged"
    code, out, err = run_cli("run", "paper-nsmc", "--out", str(out_dir),
                             "--set", "controller.adaptation_sign=paper",
                             "--set", "sim.t_final=5", "--quiet")
    assert code == 1
    assert (out_dir / "result.nc").is_file()
    metrics = json.loads((out_dir / "metrics.json").read_text())
    assert metrics["status"] == "diverged"
    assert err.count("\n") == 1 and err.startswith("diverged: ")
    assert err.strip() == metrics["message"]
    assert " quad " in err and "at t = " in err
    assert metrics["message"] in out


def test_register_command_adds_a_subcommand(run_cli, monkeypatch):
    calls = []

    def add_echo(commands):
        p = commands.add_parser("echo-test")
        arguments.add_scenario_arguments(p)
        p.set_defaults(func=lambda args: calls.append(arguments.scenario_from_args(args)) or 0)

    monkeypatch.setattr(cli, "_COMMANDS", list(cli._COMMANDS))
    cli.register_command(add_echo)
    code, _, err = run_cli("echo-test", "paper-nsmc", "--set", "sim.t_final=2")
    assert code == 0, err
    assert calls[0].sim.t_final == 2.0


# --- layout: one module per command ----------------------------------------------------------

def _subcommands(parser) -> dict:
    return next(a.choices for a in parser._actions
                if isinstance(a, argparse._SubParsersAction))


@pytest.mark.parametrize("name", COMMANDS)
def test_each_command_lives_in_its_own_module(name):
    module = importlib.import_module(f"quadpayload.cli.{name}")
    assert callable(getattr(module, f"add_{name}"))
    func = _subcommands(cli.build_parser())[name].get_default("func")
    assert func.__module__ == module.__name__
    assert not hasattr(cli, f"cmd_{name}") and not hasattr(cli, f"add_{name}")


def test_the_parser_has_exactly_the_shipped_commands():
    assert tuple(_subcommands(cli.build_parser())) == COMMANDS


# --- keys ---------------------------------------------------------------------------------------

def _key_lines(out: str) -> dict[str, str]:
    """The first line of every key in 'quadpayload keys' output, by key."""
    return {line.split()[0]: line for line in out.splitlines() if line.startswith("  ")
            and not line.startswith("      ") and "(no keys" not in line}


def test_keys_of_one_section(run_cli):
    code, out, err = run_cli("keys", "cable")
    assert code == 0 and err == ""
    lines = _key_lines(out)
    assert set(lines) == {"cable.length", "cable.stiffness", "cable.damping"}
    # the range from PositiveFloat (> 0) and the field's lt=1000, the unit from quantity()
    assert lines["cable.length"].split()[1:] == ["number", "=", "4", "(0,", "1000)", "[m]"]
    assert "L, below the 1 km position limit of a run" in out


def test_keys_show_unit_and_range_of_a_known_key(run_cli):
    code, out, _ = run_cli("keys", "formation")
    assert code == 0
    # alpha in (0, pi/2): pi/2 = 1.5707963... printed to 6 significant digits
    lines = _key_lines(out)
    assert lines["formation.alpha"].split()[1:] == [
        "number", "=", "0.523599", "(0,", "1.5708)", "[rad]"]
    assert lines["formation.n"].split()[1:] == ["integer", "=", "3", ">=", "2"]


def test_keys_of_all_sections(run_cli):
    code, out, err = run_cli("keys")
    assert code == 0 and err == ""
    headings = [line for line in out.splitlines() if line and not line.startswith(" ")]
    assert [h for h in headings if ".kind:" not in h and ".model:" not in h] == list(sections())
    assert {"quadrotor", "controller", "plant", "sim", "initial", "leader"} <= set(sections())
    assert set(_key_lines(out)) == {r.key for r in scenario_keys()}
    # every controller kind has its own group, its own keys in it
    for kind in ("smc_known", "smc_unknown", "nsmc", "none"):
        assert f"controller.kind: {kind}" in headings
    groups = out.split("\ncontroller.kind: ")
    nsmc = next(g for g in groups if g.startswith("nsmc\n"))
    known = next(g for g in groups if g.startswith("smc_known\n"))
    assert "controller.k_n" in nsmc and "controller.k_n" not in known
    assert "controller.lambda" in nsmc and "controller.lambda" in known
    # a part's own keys in the group of its model, after its stage's
    assert "plant.model: rigid" in headings and "actuators.model: rotors" in headings
    rotors = out.split("\nactuators.model: rotors\n")[1].split("\n\n")[0]
    assert "actuators.time_constant" in rotors and "actuators.f_max" not in rotors


def test_keys_of_an_unknown_section_exit_2_with_one_line(run_cli):
    code, out, err = run_cli("keys", "bogus")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("quadpayload: error: keys: ")
    assert "'bogus'" in err and "sim, initial" in err and "controller" in err


def test_key_records_read_the_constraints_and_units():
    by_key = {(r.key, r.kind): r for r in scenario_keys()}
    lam = by_key[("controller.lambda", "nsmc")]
    assert lam.bounds == ((">", 0.0), ("<=", 100.0)) and lam.unit == "1/s"
    yaw = by_key[("leader.yaw", "circle")]     # Angle: within one turn either way
    assert yaw.bounds == ((">=", -2 * 3.141592653589793), ("<=", 2 * 3.141592653589793))
    assert by_key[("plant.model", None)].choices == ("paper", "cable", "rigid")
    assert by_key[("leader.points[].t", "waypoints")].required
    assert ("controller.k_n", "smc_known") not in by_key


def test_every_key_has_a_description_and_every_number_a_unit():
    for r in scenario_keys():
        assert r.description, r.key
        if "number" in r.type:
            assert r.unit, f"{r.key} holds a physical quantity without a unit"
        if r.type == "choice":
            assert r.choices and r.unit is None, r.key


def test_docs_keys_md_is_generated_from_the_schema():
    # a fresh interpreter: the tests register extra controllers in this process
    proc = subprocess.run([sys.executable, "-m", "quadpayload", "keys", "--markdown"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("<!-- Generated by `quadpayload keys --markdown > docs/keys.md`")
    assert (DOCS / "keys.md").read_text() == proc.stdout, (
        "docs/keys.md is stale: regenerate it with 'quadpayload keys --markdown > docs/keys.md'")


def test_conventions_link_the_key_reference_instead_of_listing_keys():
    text = (DOCS / "conventions.md").read_text()
    assert "(keys.md)" in text
    assert "| `quadrotor.mass` |" not in text and "| `sim.t_final`" not in text
