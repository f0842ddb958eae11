"""Shared fixtures: short runs of the shipped scenarios, a saved run folder that holds every
variable, and the command line run in-process."""

from __future__ import annotations

import pytest

from quadpayload import load_scenario, simulate


@pytest.fixture(scope="session")
def run():
    """``run(sid, **overrides)``: simulate a shipped scenario with dotted overrides."""

    def run(sid: str, **overrides):
        return simulate(load_scenario(sid, overrides))

    return run


@pytest.fixture(scope="session")
def cable_nsmc_folder(tmp_path_factory):
    """A saved 1 s cable-plant NSMC run: it holds every variable (payload, tensions, weights)."""
    out = tmp_path_factory.mktemp("run") / "cable-nsmc"
    simulate(load_scenario("cable-nsmc", {"sim.t_final": 1.0})).save(out)
    return out


@pytest.fixture(scope="session")
def paper_nsmc_folder(tmp_path_factory):
    """A saved 1 s NSMC run on the paper's plant P1: no payload state, no cables."""
    out = tmp_path_factory.mktemp("run") / "paper-nsmc"
    simulate(load_scenario("paper-nsmc", {"sim.t_final": 1.0})).save(out)
    return out


@pytest.fixture
def run_cli(capsys):
    """``run_cli(*argv)``: ``quadpayload argv...`` in-process; returns (exit code, stdout,
    stderr)."""
    from quadpayload.cli import main

    def run_cli(*argv: str) -> tuple[int, str, str]:
        code = main(list(argv))
        out, err = capsys.readouterr()
        return code, out, err

    return run_cli


@pytest.fixture
def no_simulation(monkeypatch):
    """Bad input must be refused before anything runs: any simulation fails the test."""

    def refuse(*args, **kwargs):
        raise AssertionError("a simulation started although the input is bad")

    monkeypatch.setattr("quadpayload.sim.simulation.simulate", refuse)
    monkeypatch.setattr("quadpayload.sim.batch.simulate_batch", refuse)


# shipped scenarios that the default suite runs where a check applies to all of them (one per
# plant, the two controllers that cover the others' code); the rest run under -m slow, since
# every combination of parts compiles its own integrator (about 10 s each, cold)
FAST_SHIPPED = ("paper-nsmc", "cable-smc-unknown")


def shipped_params(ids):
    """``ids`` as pytest params, those outside :data:`FAST_SHIPPED` marked slow."""
    return [pytest.param(sid, marks=() if sid in FAST_SHIPPED else pytest.mark.slow)
            for sid in ids]
