"""Running a tune: Optuna's ask/tell over batches of trials, each batch's training runs on the
batch kernel in resumable chunks (:func:`~quadpayload.sweep.execute.run_chunks`: in this
process or on Dask), the study kept in Optuna's journal storage in the output folder.

Determinism and resumption: trial 0 is the contestant's own gains; before trial n is asked
the sampler is seeded from (seed, n) alone (:meth:`TuneSetup.sampler_seed`), and batch b is
always trials ``[b K, (b + 1) K)``. A tune killed anywhere — between trials, inside a batch,
inside a chunk — and run again finds its trials in the journal, asks the missing ones of the
batch it was in, evaluates the trials not yet told (their finished chunks are skipped) and
goes on: it asks exactly what an uninterrupted tune asks, and ends with the same best trial.
docs/tuning.md.
"""

from __future__ import annotations

import json
import time as _time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from quadpayload.sim.lock import folder_lock
from quadpayload.sim.store import atomic_write_text
from quadpayload.study.field.study import COLUMNS, run_field_chunk
from quadpayload.study.tune.objective import score
from quadpayload.study.tune.setup import TuneSetup
from quadpayload.sweep.execute import run_chunks
from quadpayload.sweep.spec import SweepError

STUDY_NAME = "tune"
JOURNAL = "journal.log"


@dataclass
class TuneOutcome:
    trials: pd.DataFrame            # one row per finished trial (study/tune/files.py)
    complete: bool                  # every one of setup.trials is finished
    best: dict[str, Any] | None     # number, score, params of the best trial
    files: dict[str, Path] = field(default_factory=dict)
    trials_run: int = 0
    wall_time_s: float = 0.0


def _optuna():
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna


def _sampler(setup: TuneSetup, number: int):
    optuna = _optuna()
    seed = setup.sampler_seed(number)
    if setup.sampler == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed)
    startup = max(2, min(10, setup.trials // 4))
    return optuna.samplers.TPESampler(seed=seed, n_startup_trials=startup, multivariate=True)


def open_study(setup: TuneSetup, out: Path):
    """The tune's Optuna study in ``out/journal.log`` (created, or loaded to continue);
    refuses (SweepError) a folder that holds another tune."""
    optuna = _optuna()
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    manifest = out / "tune.json"
    want = {"fingerprint": setup.fingerprint(), "setup": setup.description()}
    if manifest.is_file():
        have = json.loads(manifest.read_text())
        if have.get("fingerprint") != want["fingerprint"]:
            raise SweepError(f"{out}: holds another tune (another contestant, space, training "
                             f"set, sampler, seed or batch); use a new --out")
    else:
        atomic_write_text(manifest, json.dumps(want, indent=2, default=str) + "\n")
    storage = JournalStorage(JournalFileBackend(str(out / JOURNAL)))
    study = optuna.create_study(study_name=STUDY_NAME, storage=storage, direction="maximize",
                                load_if_exists=True)
    if not study.get_trials(deepcopy=False):
        study.enqueue_trial(setup.defaults, user_attrs={"default": True})
    return study


def _suggest(trial, setup: TuneSetup) -> dict[str, Any]:
    params = {}
    for t in setup.space:
        if t.type == "choice":
            params[t.key] = trial.suggest_categorical(t.key, list(t.choices))
        elif t.type == "int":
            params[t.key] = trial.suggest_int(t.key, int(t.low), int(t.high), log=t.log)
        else:
            params[t.key] = trial.suggest_float(t.key, t.low, t.high, log=t.log)
    return params


def _evaluate_batch(setup: TuneSetup, trials: list[tuple[int, dict]], out: Path, *,
                    scheduler, workers, chunk_size) -> pd.DataFrame:
    """The training runs of ``trials`` (number, params), one run_chunks job in
    ``out/batches/`` (its chunks stay there: a killed batch continues)."""
    first = trials[0][0]
    folder = out / "batches" / f"batch-{first // setup.batch:05d}"
    done = run_chunks(setup.batch_plan(trials), run_field_chunk, COLUMNS, folder,
                      scheduler=scheduler, workers=workers, chunk_size=chunk_size,
                      progress=False)
    if not done.complete:   # pragma: no cover - run_chunks runs every chunk without max_chunks
        raise SweepError(f"{folder}: the batch's runs are not complete")
    return done.table


def run_tune(setup: TuneSetup, out: str | Path, *, scheduler: Any = None,
             workers: int | None = None, chunk_size: int | None = None,
             max_trials: int | None = None, progress: bool = True,
             files: bool = True, command: str | None = None) -> TuneOutcome:
    """Run (or continue) the tune ``setup`` into folder ``out``: its journal, its batches'
    chunks and, once ``setup.trials`` trials are finished (and with ``files``), best.yaml,
    trials.parquet, figures/ and report.md (study/tune/files.py). ``max_trials`` stops after
    that many newly finished trials (the tune is then partial: run it again to continue);
    ``command`` is recorded in best.yaml and the report."""
    start = _time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _optuna()
    from optuna.trial import Trial, TrialState

    with folder_lock(out):
        study = open_study(setup, out)
        told = 0
        bar = None
        if progress:
            from tqdm.auto import tqdm

            bar = tqdm(total=setup.trials, unit="trial", desc=f"tune {setup.contestant.label}",
                       dynamic_ncols=True)
        try:
            while max_trials is None or told < max_trials:
                trials = study.get_trials(deepcopy=False)
                finished = {t.number for t in trials if t.state.is_finished()}
                if bar is not None:
                    bar.n = min(len(finished), setup.trials)
                    bar.refresh()
                if len(finished) >= setup.trials:
                    break
                pending = [t.number for t in trials
                           if not t.state.is_finished() and t.state != TrialState.WAITING]
                b = (min(pending) if pending else len(finished)) // setup.batch
                numbers = range(b * setup.batch, min((b + 1) * setup.batch, setup.trials))
                asked = {t.number: t for t in trials if t.state != TrialState.WAITING}
                batch: list[tuple[int, dict]] = []
                handles = {}
                for n in numbers:
                    if n in asked:
                        frozen = asked[n]
                        handles[n] = Trial(study, frozen._trial_id)
                        batch.append((n, dict(frozen.params)))
                        continue
                    study.sampler = _sampler(setup, n)
                    trial = study.ask()
                    if trial.number != n:   # pragma: no cover - the journal is this tune's own
                        raise SweepError(f"{out}: trial {trial.number} asked where {n} was due")
                    handles[n] = trial
                    batch.append((n, _suggest(trial, setup)))
                runs = _evaluate_batch(setup, batch, out, scheduler=scheduler,
                                       workers=workers, chunk_size=chunk_size)
                for n, _ in batch:
                    if n in finished:
                        continue
                    if max_trials is not None and told >= max_trials:
                        break
                    result = score(runs[runs["controller"] == f"trial-{n:05d}"])
                    for key, value in result.items():
                        handles[n].set_user_attr(key, value)
                    study.tell(n, result["score"])
                    told += 1
                    if bar is not None:
                        bar.update(1)
                        bar.set_postfix(best=f"{study.best_value:.3f}")
        finally:
            if bar is not None:
                bar.close()
        from quadpayload.study.tune.files import trials_table, write_tune_files

        table = trials_table(study)
        complete = len(table) >= setup.trials
        best = None
        if len(table):
            b = study.best_trial
            best = {"number": b.number, "score": b.value, "params": dict(b.params)}
        written: dict[str, Path] = {}
        if complete and files:
            written = write_tune_files(setup, study, table, out, scheduler=scheduler,
                                       workers=workers, chunk_size=chunk_size,
                                       command=command)
    return TuneOutcome(trials=table, complete=complete, best=best, files=written,
                       trials_run=told, wall_time_s=_time.perf_counter() - start)
