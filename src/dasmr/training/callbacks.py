"""SB3 callbacks of a training run: episode log, checkpoints, validation, progress bar, clean stop
on Ctrl-C."""

from __future__ import annotations

import os
import signal
import sys
import time
import warnings
from collections.abc import Callable, Mapping
from multiprocessing import active_children, get_context
from multiprocessing.pool import AsyncResult, Pool
from multiprocessing.process import BaseProcess
from pathlib import Path
from types import FrameType
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback
from tqdm import tqdm

from dasmr.deploy.export import export_policy
from dasmr.envs.config import EnvConfig
from dasmr.evaluation.evaluate import goal_set_metrics
from dasmr.evaluation.goalsets import unseen_goals
from dasmr.training.averaging import ActorAverage
from dasmr.training.checkpoint import save_checkpoint
from dasmr.training.config import ValidationConfig
from dasmr.training.monitor import Episode, EpisodeLog
from dasmr.training.validation_log import (
    AVERAGE,
    BEST_MODEL,
    CURRENT,
    ValidationLog,
    ValidationRow,
    first_validation_step,
    validation_due,
)


class EpisodeLogger(BaseCallback):
    """Collects finished episodes into an :class:`EpisodeLog` (CSV) and TensorBoard."""

    def __init__(self, log: EpisodeLog) -> None:
        super().__init__()
        self.log = log
        self.start_time = time.monotonic()
        self._collided: list[bool] = []
        self._left: list[bool] = []

    def _on_training_start(self) -> None:
        self._collided = [False] * self.training_env.num_envs
        self._left = [False] * self.training_env.num_envs

    def elapsed_s(self) -> float:
        return time.monotonic() - self.start_time

    def _on_step(self) -> bool:
        for i, info in enumerate(self.locals["infos"]):
            self._collided[i] |= bool(info.get("collision", False))
            self._left[i] |= bool(info.get("out_of_bounds", False))
            if "episode" not in info:  # set by SB3's Monitor wrapper at the episode's end
                continue
            episode = Episode(
                reward=float(info["episode"]["r"]),
                length=int(info["episode"]["l"]),
                success=bool(info.get("is_success", False)),
                collided=self._collided[i],
                left_workspace=self._left[i],
            )
            self._collided[i] = self._left[i] = False
            row = self.log.add(episode, self.num_timesteps, self.elapsed_s())
            if row is not None:
                for key in ("mean_reward", "success_rate", "collision_rate", "out_of_bounds_rate"):
                    self.logger.record(f"monitor/{key}", row[key])
                self.logger.dump(self.num_timesteps)
        return True


class Checkpointer(BaseCallback):
    """Saves model, replay buffer and log state (and the actor's moving average, if the run keeps
    one) every ``every`` steps, and stops on a signal.

    Saving happens when a rollout starts: SB3 stores a step's transition after ``on_step`` and
    trains after the rollout, so only then do step counter, buffer and gradient steps agree.
    After a signal it saves there and ends training at the next step (whose transition, never
    checkpointed, is dropped).
    """

    def __init__(
        self,
        run_dir: Path,
        every: int,
        keep: int,
        episodes: EpisodeLogger,
        stopper: StopOnSignal,
        average: ActorAverage | None = None,
    ) -> None:
        super().__init__()
        self.run_dir = run_dir
        self.average = average
        self.every = every
        self.keep = keep
        self.episodes = episodes
        self.stopper = stopper
        self.last_saved_step = -1
        self.stopping = False

    def _on_training_start(self) -> None:
        self.last_saved_step = self.model.num_timesteps

    def _on_rollout_start(self) -> None:
        if self.stopper.requested is not None:
            self.save()
            self.stopping = True
        elif self.model.num_timesteps - self.last_saved_step >= self.every:
            self.save()

    def _on_step(self) -> bool:
        return not self.stopping

    def save(self) -> None:
        """Write a checkpoint now (no-op if one exists for this step)."""
        if self.model.num_timesteps == self.last_saved_step:
            return
        meta = {"log": self.episodes.log.state(self.episodes.elapsed_s())}
        extras = {}
        if self.average is not None:
            self.average.update(self.model)  # idempotent: the validator may not have run yet
            extras[ActorAverage.FILE] = self.average.to_bytes()
        save_checkpoint(self.run_dir, self.model, meta, self.keep, extras)
        self.last_saved_step = self.model.num_timesteps


class Validator(BaseCallback):
    """Validates the deterministic actor every ``config.every_steps`` steps (from
    ``config.start_fraction`` of the run on), and on demand.

    It exports the actor (the numpy MLP that ``dasmr evaluate`` rolls out too), drives it to the
    validation goals through the evaluation's one rollout loop, logs the row and saves the model as
    ``best_model.zip`` when the row is the best so far. It runs where a rollout starts, as the
    checkpoints do, so a validated model is one whose step, buffer and gradient updates agree.

    With ``config.in_background`` the rollouts run in a worker process (spawned, so it holds no
    JAX state) while training goes on: the model is snapshotted to ``validation_candidate.zip``
    when its validation starts, and the finished validation is recorded at a later rollout start
    (at most one is in flight). The final validation, which has the cores to itself, rolls each
    actor out in a worker of its own (``validate(final=True)``). Call :meth:`wait` before reading
    the log and :meth:`close` at the end of training.

    With an :class:`~dasmr.training.averaging.ActorAverage` it folds the actor into the average
    after every update phase, and each validation from ``config.average_start_fraction`` of
    the run's total steps on validates both actors: a row each (current first, so a tie keeps the
    current actor), either of which may become the best model.
    """

    CANDIDATE = "validation_candidate.zip"
    AVERAGE_CANDIDATE = "validation_candidate_average.zip"
    KEPT_POLICIES = "validated_policies"
    """Where ``config.keep_policies`` writes each validated actor's npz export."""

    def __init__(
        self,
        run_dir: Path,
        env_config: EnvConfig,
        config: ValidationConfig,
        clock: Callable[[], float],
        average: ActorAverage | None = None,
        metadata: Mapping[str, object] | None = None,
    ) -> None:
        super().__init__()
        self.run_dir = run_dir
        self.metadata = dict(metadata) if metadata is not None else {"source": str(run_dir)}
        """What each validated actor's export records besides its step and actor
        (:func:`dasmr.training.rundir.export_metadata`), so that a kept one can be evaluated on
        the run's task (``dasmr evaluate --policy``)."""
        self.average = average
        self.average_start_fraction = config.average_start_fraction
        self.average_from = 0.0
        """The first step whose validation rolls out the average too; set from the run's total
        when training starts (0, every validation, for a validator used outside training)."""
        self.every = config.every_steps
        self.start_fraction = config.start_fraction
        self.validate_from = 0
        """Windows of ``every`` steps that begin before this step are not validated; set from the
        run's total when training starts, as :attr:`average_from` is."""
        self.in_background = config.in_background
        self.keep_policies = config.keep_policies
        self.goals = unseen_goals(env_config, config.episodes, config.goal_seed)
        self.env_config = env_config
        self.clock = clock
        """The run's wall-clock time so far [s] (a resumed run continues its own)."""
        self.log = ValidationLog(run_dir)
        self.last_step = -1
        self._pool: Pool | None = None
        self._workers: list[BaseProcess] = []
        """The pool's worker processes, watched so that a killed one cannot hang :meth:`wait`."""
        self._pending: tuple[AsyncResult[list[dict[str, object]]], list[str], int, float] | None = None
        """The validation in flight: its result (metrics per actor), the actors, step and
        wall-clock time at its start."""

    def _on_training_start(self) -> None:
        # The last validation kept in the log (restored to the checkpoint on resume), not the
        # step training starts from: a run resumed mid-window validates where it would have.
        rows = self.log.rows()
        self.last_step = rows[-1].steps if rows else 0
        # SB3 hands callbacks the run's whole total (a resume's remaining steps plus those done),
        # so a resume with a new total moves the start with it.
        total = int(self.locals["total_timesteps"])
        if self.every > 0:
            self.validate_from = first_validation_step(self.every, self.start_fraction, total)
        self.average_from = self.average_start_fraction * total

    def _on_rollout_start(self) -> None:
        if self.average is not None:
            self.average.update(self.model)
        if self._pending is not None and self._pending[0].ready():
            self.wait()
        step = self.model.num_timesteps
        # A window is validated if it begins at or after the start: the same grid as a run
        # validating throughout, resumed or not.
        if validation_due(step, self.last_step, self.every) and step >= self.validate_from:
            self.validate()

    def _on_step(self) -> bool:
        return True

    def validate(self, final: bool = False) -> None:
        """Validate the current deterministic actor on every validation goal; keep it if best.

        In the background this starts the validation (after the one in flight is recorded), in
        one worker while training goes on; ``final`` (training has ended): each actor in a worker
        of its own, side by side on the cores training no longer uses. The rows are the same.
        """
        step, wall_time_s = int(self.model.num_timesteps), round(self.clock(), 3)
        self.last_step = step
        metadata = {**self.metadata, "steps": step}
        policies = {CURRENT: export_policy(self.model, metadata)}
        if self.average is not None and step >= self.average_from:
            self.average.update(self.model)  # the updates since the last rollout (end of training)
            with self.average.installed(self.model):
                policies[AVERAGE] = export_policy(self.model, {**metadata, "actor": AVERAGE})
        if self.keep_policies:
            for actor, policy in policies.items():
                path = kept_policy_path(self.run_dir, step, actor)
                path.parent.mkdir(exist_ok=True)
                policy.save(path)
        if not self.in_background:
            for actor, policy in policies.items():
                metrics = goal_set_metrics(policy, self.env_config, self.goals)
                self._record(metrics, step, wall_time_s, actor, None)
            return
        self.wait()
        for actor in policies:
            self._save(actor, self._candidate(actor))
        if self._pool is not None and not all(worker.is_alive() for worker in self._workers):
            self.close()  # a worker died while idle: a new pool, whose workers wait() can watch
        if self._pool is None:
            before = set(active_children())
            # A worker per actor validated, for the final validation; training's use one.
            workers = 1 if self.average is None else 2
            self._pool = get_context("spawn").Pool(workers, initializer=_ignore_interrupt)
            self._workers = [p for p in active_children() if p not in before]
        tasks = [(policy, self.env_config, self.goals) for policy in policies.values()]
        # One chunk goes to one worker: while training, all the actors in one; at the end, one each.
        chunksize = 1 if final else len(tasks)
        result = self._pool.starmap_async(goal_set_metrics, tasks, chunksize=chunksize)
        self._pending = (result, list(policies), step, wall_time_s)

    def wait(self) -> None:
        """Record the validation in flight, if any, once it has finished (blocks until then).

        A worker killed meanwhile (SIGTERM to the whole process group, the OOM killer) takes its
        validation with it, and the pool would wait for that result forever: the validation is
        then dropped with a warning, as :meth:`close` drops an unfinished one.
        """
        if self._pending is None:
            return
        result, actors, step, wall_time_s = self._pending
        while not result.ready():
            if not all(worker.is_alive() for worker in self._workers):
                warnings.warn(
                    f"the validation worker died during the validation at step {step}: it is not "
                    "recorded (a resumed run validates there again)",
                    RuntimeWarning,
                    stacklevel=2,
                )
                self.close()
                return
            result.wait(timeout=1.0)
        self._pending = None
        for actor, metrics in zip(actors, result.get(), strict=True):
            self._record(metrics, step, wall_time_s, actor, self._candidate(actor))

    def close(self) -> None:
        """Stop the worker; a validation still in flight is dropped, with its model snapshot
        (a resumed run validates again where that row is missing)."""
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool, self._workers = None, []
        if self._pending is not None:
            for actor in self._pending[1]:
                self._candidate(actor).unlink(missing_ok=True)
            self._pending = None

    def _candidate(self, actor: str) -> Path:
        """Where the model of ``actor`` waits for its background validation."""
        return self.run_dir / (self.AVERAGE_CANDIDATE if actor == AVERAGE else self.CANDIDATE)

    def _save(self, actor: str, path: Path) -> None:
        """Save the model with ``actor`` (the current one or the average) as its actor."""
        if actor == AVERAGE:
            assert self.average is not None
            with self.average.installed(self.model):
                self.model.save(path)
        else:
            self.model.save(path)

    def _record(
        self, metrics: dict[str, object], step: int, wall_time_s: float, actor: str, snapshot: Path | None
    ) -> None:
        """Log one validation's row; keep its model (``snapshot``, or the model now with that
        actor) if best."""
        row = ValidationRow.from_metrics(metrics, step, wall_time_s, actor)
        if self.log.add(row):
            if snapshot is None:
                snapshot = self.run_dir / "best_model.tmp.zip"
                self._save(actor, snapshot)
            os.replace(snapshot, self.run_dir / BEST_MODEL)
            self.log.mark_best(row)
        elif snapshot is not None:
            snapshot.unlink()
        prefix = "validation" if actor == CURRENT else f"validation_{actor}"
        for key in ("success_rate", "ae_mean", "spl", "collision_rate"):
            self.logger.record(f"{prefix}/{key}", getattr(row, key))
        self.logger.dump(row.steps)


def kept_policy_path(run_dir: Path, step: int, actor: str) -> Path:
    """Where ``validation.keep_policies`` keeps the export of ``actor`` validated at ``step``
    (zero-padded, so that the files sort by step)."""
    return run_dir / Validator.KEPT_POLICIES / f"{step:07d}-{actor}.npz"


def _ignore_interrupt() -> None:
    """In the validation worker: Ctrl-C reaches the whole process group, and is the training
    process's to handle (it saves a checkpoint and waits for the validation in flight). SIGTERM
    still ends the worker: ``Pool.terminate`` relies on it, and would otherwise hang whenever the
    pool's shutdown sentinel does not reach the worker first."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class ProgressBar(BaseCallback):
    """A tqdm bar with steps, steps/s, ETA, the windowed training success rate and the best
    validation success rate so far."""

    def __init__(
        self,
        total_steps: int,
        episodes: EpisodeLogger,
        validation: ValidationLog | None = None,
        disable: bool = False,
    ) -> None:
        super().__init__()
        self.total_steps = total_steps
        self.episodes = episodes
        self.validation = validation
        self.disable = disable
        self.bar: tqdm | None = None

    def _on_training_start(self) -> None:
        self.bar = tqdm(
            total=self.total_steps,
            initial=self.model.num_timesteps,
            unit="step",
            dynamic_ncols=True,
            disable=self.disable,
            file=sys.stderr,
            smoothing=0.05,
        )

    def _on_step(self) -> bool:
        assert self.bar is not None
        self.bar.update(self.model.num_timesteps - self.bar.n)
        if self.num_timesteps % 200 == 0:
            stats = self.episodes.log.stats()
            postfix = {"SR": f"{100 * stats['success_rate']:.0f}%", "ep": self.episodes.log.episodes}
            best = self.validation.best if self.validation is not None else None
            if best is not None:
                postfix["best_val_SR"] = f"{best.success_rate:.0f}%@{best.steps}"
            self.bar.set_postfix(postfix, refresh=False)
        return True

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()


class StopOnSignal(BaseCallback):
    """Records the first SIGINT/SIGTERM, or the first rollout start at or after
    ``stop_at_step``; :class:`Checkpointer` then saves and stops cleanly.

    A second signal interrupts at once (KeyboardInterrupt), for a user who really wants out. It
    must come before the checkpointer in the callback list, so that the stop at a step is saved at
    that same rollout start (where the validator, after the checkpointer, still validates it).
    """

    STEP_REACHED = "stop_at_step"
    """The stop reason once ``stop_at_step`` is reached."""

    def __init__(self, stop_at_step: int | None = None) -> None:
        super().__init__()
        self.requested: str | None = None
        self.stop_at_step = stop_at_step
        self._previous: dict[int, Any] = {}

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        if self.requested is not None:
            raise KeyboardInterrupt
        self.requested = signal.Signals(signum).name
        print(f"\n{self.requested}: saving a checkpoint and stopping (again to abort)", file=sys.stderr)

    def _on_training_start(self) -> None:
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._previous[sig] = signal.signal(sig, self._handler)

    def _on_rollout_start(self) -> None:
        reached = self.stop_at_step is not None and self.num_timesteps >= self.stop_at_step
        if reached and self.requested is None:
            self.requested = self.STEP_REACHED

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()
