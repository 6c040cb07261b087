"""Gain tuning with optuna: trials are ordinary runs on the same Dask cluster as sweeps.

```yaml
base: ../examples/ur5_position.yaml
fixed: {plant.torque_limits: urdf}   # keys set in every trial
search:
  controller.kinematic.Kp: {log_uniform: [0.1, 10.0]}
  controller.dynamic.Kd: {uniform: [10.0, 200.0]}
objective: {metric: rms_path_error, direction: minimize}
constraints:                       # a trial that breaks one is infeasible
  - {metric: status, equals: complete}
  - {metric: saturation_time_0, at_most: 0.0}
trials: 40
seed: 0
```

The study lives in ``DIR/study.journal`` (optuna's journal storage: a log of JSON lines,
appended as trials are told), so an interrupted tuning resumes where it stopped (a folder of
an earlier pfollow, with optuna's SQLite ``DIR/study.db``, resumes from that);
``DIR/best.yaml`` is the base configuration with the best feasible values, which
``pfollow run`` takes as it is, and ``DIR/history.png`` and ``DIR/importances.png`` are
optuna's figures.
"""

from __future__ import annotations

import json
import math
import time
import warnings
from collections.abc import Callable
from contextlib import ExitStack
from pathlib import Path
from typing import Any, Literal, NamedTuple

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..exceptions import PfollowError
from ..io.config import ConfigError, parse_config, read_yaml
from ..progress import progress_bar
from .extra import CONNECT_TIMEOUT, require_study
from .metrics import METRICS
from .spec import read_base, with_absolute_paths, with_values
from .sweep import run_values, session


class SearchKey(BaseModel):
    """A key's range: ``uniform`` or ``log_uniform`` [low, high] (``integer`` for whole
    numbers), or ``choice`` among values."""

    model_config = ConfigDict(extra="forbid")

    uniform: tuple[float, float] | None = None
    log_uniform: tuple[float, float] | None = None
    choice: list[Any] | None = Field(None, min_length=1)
    integer: bool = False

    @model_validator(mode="after")
    def _one(self) -> SearchKey:
        given = [k for k in ("uniform", "log_uniform", "choice") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of uniform, log_uniform, choice (got {given})")
        rng = self.uniform or self.log_uniform
        if rng is not None and not all(math.isfinite(x) for x in rng):
            raise ValueError(f"{given[0]}: {list(rng)} must be finite numbers")
        if rng is not None and not rng[0] < rng[1]:
            raise ValueError("the range needs low < high")
        if self.log_uniform is not None and self.log_uniform[0] <= 0:
            raise ValueError("log_uniform: needs 0 < low")
        if self.integer and rng is not None and not all(float(x).is_integer() for x in rng):
            raise ValueError(f"integer: the range {list(rng)} needs whole-number ends")
        if self.choice is not None and not all(
            v is None or isinstance(v, bool | int | float | str) for v in self.choice
        ):
            raise ValueError(
                "choice: optuna draws among numbers, strings or booleans; a list (a diagonal "
                "gain) is not one: give its entries as separate keys"
            )
        return self

    def distribution(self):
        import optuna  # deferred, the study extra may be missing; start-up

        if self.choice is not None:
            return optuna.distributions.CategoricalDistribution(self.choice)
        low, high = self.uniform or self.log_uniform or (0.0, 0.0)  # (one is given: checked)
        log = self.log_uniform is not None
        if self.integer:
            return optuna.distributions.IntDistribution(int(low), int(high), log=log)
        return optuna.distributions.FloatDistribution(low, high, log=log)


class Objective(BaseModel):
    model_config = ConfigDict(extra="forbid")
    metric: str
    direction: Literal["minimize", "maximize"] = "minimize"


class Constraint(BaseModel):
    """One of ``at_most``, ``at_least`` (numbers) or ``equals`` on a metric's column."""

    model_config = ConfigDict(extra="forbid")
    metric: str
    at_most: float | None = None
    at_least: float | None = None
    equals: Any = None

    @model_validator(mode="after")
    def _one(self) -> Constraint:
        given = [k for k in ("at_most", "at_least", "equals") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of at_most, at_least, equals (got {given})")
        return self

    def violation(self, row: dict) -> float:
        """How far ``row`` breaks the constraint (<= 0: kept), as optuna's constraints want."""
        value = row.get(self.metric)
        if self.equals is not None:
            return 0.0 if value == self.equals else 1.0
        if not isinstance(value, int | float) or math.isnan(value):
            return 1.0
        if self.at_most is not None:
            return value - self.at_most
        if self.at_least is not None:
            return self.at_least - value
        return 0.0  # (unreachable: a constraint gives exactly one of the three)


class TuneSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")
    base: str | dict[str, Any]
    fixed: dict[str, Any] = Field(default_factory=dict)
    """Dotted keys set in every trial."""
    search: dict[str, SearchKey] = Field(min_length=1)
    objective: Objective
    constraints: list[Constraint] = Field(default_factory=list)
    trials: int = Field(ge=1, le=100_000)
    seed: int = 0


def _columns() -> str:
    return "a metric name or a per-joint column such as max_torque_0"


def _check_metric(name: str, where: str) -> None:
    if name in METRICS or any(name.startswith(m + "_") for m in METRICS):
        return
    raise ConfigError(f"{where}: {name!r} is not {_columns()}; metrics: {sorted(METRICS)}")


class Tuning(NamedTuple):
    spec: TuneSpec
    base: dict
    base_dir: Path
    source: str


def load_tune_file(path: str | Path) -> Tuning:
    """Read and validate a tuning file (one :class:`ConfigError` naming the key)."""
    path = Path(path)
    try:
        spec = TuneSpec.model_validate(read_yaml(path))
    except ValidationError as exc:
        err = exc.errors()[0]
        raise ConfigError(f"{path}: {'.'.join(map(str, err['loc']))}: {err['msg']}") from None
    _check_metric(spec.objective.metric, f"{path}: objective.metric")
    for i, c in enumerate(spec.constraints):
        _check_metric(c.metric, f"{path}: constraints.{i}.metric")
    base, base_dir = read_base(spec.base, spec.fixed, path)
    ends = {k: (list(s.choice) if s.choice else list(s.uniform or s.log_uniform or ()))
            for k, s in spec.search.items()}  # fmt: skip
    low = {k: values[0] for k, values in ends.items()}
    parse_config(with_values(base, low), f"{path} (search at its low ends)")
    for key, values in ends.items():  # every choice and both ends of every range
        for value in values[1:]:
            parse_config(
                with_values(base, {**low, key: value}), f"{path} (search.{key} = {value!r})"
            )
    return Tuning(spec, base, base_dir, str(path))


class TuneSummary(NamedTuple):
    folder: Path
    trials: int
    """Trials in the study (this call's and earlier ones')."""
    ran: int
    best_value: float | None
    best_params: dict
    status: str
    wall_time: float
    cluster: str
    statuses: tuple = ()
    """Each evaluated trial's run status (``complete``, ``invalid``, ...), in trial order."""


JOURNAL = "study.journal"
"""The study's storage in its folder: optuna's journal (JSON lines, appended)."""
LEGACY_DATABASE = "study.db"
"""The SQLite storage of studies made by earlier versions, resumed as it is."""


def study_storage_path(folder: Path) -> Path:
    """The file that holds the study in ``folder``: the journal, or an earlier version's
    SQLite database where that alone is there."""
    legacy = folder / LEGACY_DATABASE
    if legacy.exists() and not (folder / JOURNAL).exists():
        return legacy
    return folder / JOURNAL


def _drop_cut_entry(journal: Path) -> None:
    """Cut a journal's last entry off where it lacks its end (a process killed while it
    wrote that entry, a JSON object): optuna passes over such a line as it reads, but the
    next entry appended would join it and make one line that no reader takes, losing the
    study. A file whose last line is no entry's beginning is not a journal: refused, as it
    is."""
    if not journal.is_file() or not journal.stat().st_size:
        return
    data = journal.read_bytes()
    complete, _, tail = data.rpartition(b"\n")
    if not tail:
        return
    if not tail.startswith(b"{"):
        raise ConfigError(
            f"{journal}: not a study journal (its last line is no entry); remove it or give "
            "another -o"
        )
    with journal.open("rb+") as f:
        f.truncate(len(complete) + 1 if complete else 0)


def _storage(path: Path):
    """optuna's storage of the file ``path``. A new study uses the journal: creating an
    SQLite one costs about a second (alembic loads every migration of optuna's schema)."""
    if path.name == LEGACY_DATABASE:
        return f"sqlite:///{path}"
    from optuna.storages import JournalStorage  # deferred, the study extra may be missing; start-up

    # deferred, the study extra may be missing; start-up
    from optuna.storages.journal import JournalFileBackend

    return JournalStorage(JournalFileBackend(str(path)))


def run_tuning(
    tuning: Tuning,
    folder: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    announce=None,
    connect_timeout: float = CONNECT_TIMEOUT,
) -> TuneSummary:
    """Run the study to ``trials`` finished trials, ``len(workers)`` at a time on the
    cluster (a ``scheduler`` must answer within ``connect_timeout`` [s]); write best.yaml
    and the figures."""
    require_study("a tuning")
    import optuna  # deferred, the study extra may be missing; start-up
    from distributed import wait  # deferred, the study extra may be missing; start-up

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    folder = Path(folder)
    db = study_storage_path(folder)
    fresh = not db.exists()
    if db.exists() and not resume:
        raise ConfigError(f"-o {folder}: holds a study already; pass --resume to continue it")
    folder.mkdir(parents=True, exist_ok=True)
    spec = tuning.spec
    if db.name == JOURNAL:
        _drop_cut_entry(db)
    try:
        study = optuna.create_study(
            storage=_storage(db), study_name="pfollow", load_if_exists=True,
            direction=spec.objective.direction,
        )  # fmt: skip
        study.get_trials(deepcopy=False)  # the whole storage read now: a damaged one fails here
    except Exception as exc:  # sqlalchemy's DatabaseError, optuna's storage errors
        raise ConfigError(
            f"{db}: not a study database ({type(exc).__name__}); remove it or give another -o"
        ) from None
    for trial in study.get_trials(states=[optuna.trial.TrialState.RUNNING]):
        study.tell(trial.number, state=optuna.trial.TrialState.FAIL)  # lost with its process
    # a resumed study goes on from where it was: its sampler seeded past the trials so far
    # (the same seed again would draw the first points again), and only evaluated trials
    # (those _finish recorded) count toward ``trials``, not those lost to a kill
    study.sampler = optuna.samplers.TPESampler(seed=spec.seed + len(study.trials))
    distributions = {k: s.distribution() for k, s in spec.search.items()}
    finished = sum(1 for t in study.trials if "status" in t.user_attrs)
    started = time.perf_counter()
    status, ran = "complete", 0
    pending: dict[Any, Any] = {}  # future -> its optuna trial
    with ExitStack() as stack:
        try:
            client, info = stack.enter_context(session(workers, scheduler, connect_timeout))
        except PfollowError:  # no cluster: a new study leaves nothing behind
            if fresh and not study.trials:
                db.unlink(missing_ok=True)
            raise
        log = stack.enter_context((folder / "trials.jsonl").open("a"))
        if announce is not None:
            announce(info)
        width = max(1, len(client.scheduler_info()["workers"]))

        bar = stack.enter_context(progress_bar(spec.trials, "tuning", "trial", initial=finished))
        try:
            while finished + ran + len(pending) < spec.trials or pending:
                while len(pending) < width and finished + ran + len(pending) < spec.trials:
                    asked = study.ask(distributions)
                    future = client.submit(
                        run_values, asked.number, dict(asked.params), tuning.base,
                        tuning.base_dir, list(METRICS), "summary", str(folder), pure=False,
                    )  # fmt: skip
                    pending[future] = asked
                done, _ = wait(list(pending), return_when="FIRST_COMPLETED")
                for future in done:
                    _finish(study, pending.pop(future), future, spec, log)
                    ran += 1
                    if bar is not None:
                        bar.update(1)
        except KeyboardInterrupt:
            status = "interrupted"
            for trial in study.get_trials(states=[optuna.trial.TrialState.RUNNING]):
                study.tell(trial.number, state=optuna.trial.TrialState.FAIL)  # none left RUNNING
    best = _best(study)
    if best is not None:
        best_config = with_absolute_paths(with_values(tuning.base, best.params), tuning.base_dir)
        text = yaml.safe_dump(best_config, sort_keys=False)
        (folder / "best.yaml").write_text(text)
    _figures(study, folder)
    total = len(study.get_trials())
    statuses = tuple(t.user_attrs["status"] for t in study.trials if "status" in t.user_attrs)
    return TuneSummary(
        folder, total, ran, None if best is None else best.value,
        {} if best is None else best.params, status, time.perf_counter() - started, info,
        statuses,
    )  # fmt: skip


def _finish(study, trial, future, spec: TuneSpec, log) -> None:
    """Tell the study a finished trial's objective and constraint violations."""
    import optuna  # deferred, the study extra may be missing; start-up

    try:
        row = future.result()
    except Exception as exc:  # a bug or a lost worker: a failed trial, not the end
        row = {"point": trial.number, "status": "error", "message": str(exc)}
    violations = [c.violation(row) for c in spec.constraints]
    for i, violation in enumerate(violations):
        trial.set_constraint(f"constraint_{i}", float(violation))
    trial.set_user_attr("violations", violations)
    trial.set_user_attr("status", row.get("status"))
    log.write(json.dumps({**row, "violations": violations}, default=float) + "\n")
    log.flush()
    value = row.get(spec.objective.metric)
    if isinstance(value, int | float) and value == value:
        study.tell(trial, float(value))
    else:
        study.tell(trial, state=optuna.trial.TrialState.FAIL)


def _best(study):
    """The best trial whose constraints all hold, or None."""
    import optuna  # deferred, the study extra may be missing; start-up

    feasible = [
        t for t in study.get_trials(states=[optuna.trial.TrialState.COMPLETE])
        if all(v <= 0 for v in t.user_attrs.get("violations", [1.0]))
    ]  # fmt: skip
    if not feasible:
        return None
    key = (lambda t: t.value) if study.direction.name == "MINIMIZE" else (lambda t: -t.value)
    return min(feasible, key=key)


def _figures(study, folder: Path) -> None:
    # deferred, start-up: matplotlib.pyplot only when used
    import matplotlib.pyplot as plt  # optuna draws with pyplot, on whatever backend is set

    # deferred, the study extra may be missing; start-up
    from optuna.visualization.matplotlib import plot_optimization_history, plot_param_importances

    figures: dict[str, Callable[..., Any]] = {
        "history.png": plot_optimization_history, "importances.png": plot_param_importances,
    }  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, plot in figures.items():
            try:
                ax = plot(study)
            except (ValueError, RuntimeError):
                continue  # no feasible trial yet, or too few to rank the keys
            ax.figure.savefig(folder / name, dpi=110, bbox_inches="tight")
            plt.close(ax.figure)
