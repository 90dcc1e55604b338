"""``train(config)``: the paper's method, from an empty run directory (or a checkpoint) to a model."""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from dasmr.envs.dasmr_env import DASMRGoalEnv
from dasmr.training.algorithms import algorithm_class, scheduled_lr_kwargs
from dasmr.training.averaging import ActorAverage
from dasmr.training.callbacks import Checkpointer, EpisodeLogger, ProgressBar, StopOnSignal, Validator
from dasmr.training.checkpoint import latest_checkpoint
from dasmr.training.config import RunConfig, auto_or_number
from dasmr.training.critic_target import CriticTargetPessimism
from dasmr.training.her_buffer import SafetyHerReplayBuffer, her_ratio
from dasmr.training.monitor import CSV_NAME, EpisodeLog
from dasmr.training.networks import goal_frame_policy_kwargs
from dasmr.training.rundir import (
    FINAL_MODEL,
    TENSORBOARD,
    create_run_dir,
    export_metadata,
    load_run_config,
    resume_config,
)
from dasmr.training.schedule import (
    critic_target_pessimism_late_step,
    exploration_noise_end_step,
    gamma_late_step,
    greedy_episode_start_step,
    learning_rate_schedule,
    n_sampled_goal_late_step,
    target_entropy_late_step,
)
from dasmr.training.training_goals import near_obstacle_goals

GOAL_SLOT = (2, 4)
"""Where X_d sits in the env's 16-number observation (see DASMRGoalEnv's observation table)."""
TRUNCATION_WARNING = "The last trajectory in the replay buffer will be truncated"
"""Start of the warning SB3's HER buffer gives when a checkpoint's unfinished episode is closed."""


@dataclass(frozen=True)
class TrainResult:
    """How a call to :func:`train` ended."""

    run_dir: Path
    steps: int
    finished: bool
    """True when the run reached its total_timesteps; False when stopped by a signal or at
    ``stop_at_step``."""
    stop_reason: str | None
    """The signal's name, :attr:`StopOnSignal.STEP_REACHED`, or None for a finished run."""


def set_step_settings(model: OffPolicyAlgorithm, config: RunConfig) -> None:
    """Give a fresh or loaded model the config's settings that act from a step on (greedy
    episodes, the end of coloured noise, the late entropy target, discount, critic-target
    pessimism and share of relabelled goals). The model never saves them, so every training
    process sets them, a resumed run from its possibly changed config."""
    a = config.algo
    model.greedy_episode_share = a.greedy_episode_share
    model.greedy_episode_start_step = greedy_episode_start_step(a)
    model.exploration_noise_end_step = exploration_noise_end_step(a)
    model.target_entropy_late = a.target_entropy_late
    model.target_entropy_late_step = target_entropy_late_step(a)
    model.gamma_late = a.gamma_late
    model.gamma_late_step = gamma_late_step(a)
    if isinstance(model, CriticTargetPessimism):
        model.critic_target_pessimism = a.critic_target_pessimism
        model.critic_target_pessimism_late = a.critic_target_pessimism_late
        model.critic_target_pessimism_late_step = critic_target_pessimism_late_step(a)
    late_goals = config.her.n_sampled_goal_late
    model.her_ratio_late = her_ratio(late_goals) if late_goals is not None else None
    model.her_ratio_late_step = n_sampled_goal_late_step(config.her, a)


def make_env(config: RunConfig, step: int = 0) -> Monitor:
    """The training env at environment step ``step`` of the run: one non-vectorised DASMR env,
    its goals from the run's ``training_goals``, with SB3's Monitor for episode stats."""
    return Monitor(near_obstacle_goals(DASMRGoalEnv(config.env), config, step))


def build_model(config: RunConfig, env: Monitor, tensorboard_dir: Path) -> OffPolicyAlgorithm:
    """A fresh SBX model with the config's algorithm, networks and replay buffer."""
    a = config.algo
    held = a.exploration_hold_steps > 1
    lr = scheduled_lr_kwargs(a)
    kwargs: dict[str, Any] = {
        "learning_rate": lr["learning_rate"],
        "buffer_size": a.buffer_size,
        "learning_starts": a.learning_starts,
        "batch_size": a.batch_size,
        "gamma": a.gamma,
        "train_freq": a.train_freq,
        "gradient_steps": a.gradient_steps,
        "policy_delay": a.policy_delay,
        "ent_coef": auto_or_number(a.ent_coef),
        "target_entropy": auto_or_number(a.target_entropy),
        # SBX's "gSDE" for SAC/CrossQ reuses one noise key until reset_noise: held Gaussian noise.
        "use_sde": held,
        "sde_sample_freq": a.exploration_hold_steps if held else -1,
        "use_sde_at_warmup": held,
        "policy_kwargs": {
            "net_arch": {"pi": list(config.networks.actor_units), "qf": list(config.networks.critic_units)},
            **lr.get("policy_kwargs", {}),
            **(
                goal_frame_policy_kwargs(
                    a.algorithm, env.observation_space, config.networks.obstacle_distance_features
                )
                if config.networks.goal_frame_features
                else {}
            ),
        },
        "seed": a.seed,
        "tensorboard_log": str(tensorboard_dir),
        "verbose": 0,
    }
    if config.her.enabled:
        kwargs["replay_buffer_class"] = SafetyHerReplayBuffer
        kwargs["replay_buffer_kwargs"] = {
            "n_sampled_goal": config.her.n_sampled_goal,
            "goal_selection_strategy": config.her.goal_selection_strategy,
            "copy_info_dict": config.her.copy_info_dict,
            "goal_in_observation": GOAL_SLOT if config.her.relabel_state_goal else None,
            "success_threshold_m": (
                config.env.distance_threshold_m if config.her.relabelled_success_terminates else None
            ),
        }
    model = algorithm_class(a)("MultiInputPolicy", env, **kwargs)
    # An instance attribute, so saved with the model and restored when a run resumes.
    model.numpy_exploration = a.numpy_exploration
    model.warmup_hold_steps = a.warmup_hold_steps
    model.exploration_noise_exponent = a.exploration_noise_exponent
    model.noise_sequence_steps = config.env.max_episode_steps
    return model


def train(
    config: RunConfig | None,
    run_dir: Path,
    *,
    resume: bool = False,
    force: bool = False,
    progress: bool = True,
    total_timesteps: int | None = None,
    overrides: Sequence[str] = (),
    stop_at_step: int | None = None,
) -> TrainResult:
    """Train (or continue training) a policy into ``run_dir``.

    New run: ``config`` is required; the directory must not exist unless ``force``.
    ``resume``: the run's own config.json is used (``config`` must be None) and training
    continues from the newest complete checkpoint, with step counter, replay buffer and the
    progress CSV continuing where the checkpoint left them. With ``total_timesteps`` a resumed
    run (finished or not) trains on to that many steps; ``overrides`` (``section.field=value``)
    may change its learning-rate schedule, its share of greedy episodes, where coloured noise
    ends, its late entropy target, discount factor and number of relabelled goals
    (:data:`~dasmr.training.rundir.RESUME_SETTINGS`);
    config.json records both. ``stop_at_step``: stop as a signal would (a checkpoint, then
    ``finished`` False, ``stop_reason`` :attr:`StopOnSignal.STEP_REACHED`) at the first rollout
    start at or after that step, which a validation due there still validates; the run's
    schedules stay those of its whole total, so a resume goes on as if it had never stopped.
    """
    # 1. The run directory and the resolved config.
    run_dir = Path(run_dir)
    if resume:
        if config is not None:
            raise ValueError("resume continues a run with its own config.json: pass no config")
        config = load_run_config(run_dir)
        checkpoint = latest_checkpoint(run_dir)
        step = checkpoint.step if checkpoint else 0
        config = resume_config(run_dir, config, step, total_timesteps, list(overrides))
    else:
        if config is None:
            raise ValueError("a new run needs a config")
        if total_timesteps is not None or overrides:
            raise ValueError(
                "total_timesteps and overrides change a resumed run; give a new run its whole config"
            )
        create_run_dir(run_dir, config, force)
        checkpoint = None

    # 2. The environment (one, non-vectorised, as in the paper).
    env = make_env(config, checkpoint.step if checkpoint is not None else 0)

    # 3. The model: fresh, or restored with its replay buffer.
    log = EpisodeLog(run_dir / CSV_NAME, config.log.window_episodes, config.log.log_every_episodes)
    tensorboard_dir = run_dir / TENSORBOARD
    algorithm = algorithm_class(config.algo)
    if checkpoint is None:
        model = build_model(config, env, tensorboard_dir)
        # Resuming a run killed before its first checkpoint starts again from step 0: its CSV
        # rows have no checkpoint to continue from and would be duplicated.
        (run_dir / CSV_NAME).unlink(missing_ok=True)
    else:
        # The schedule comes from the config, not the checkpoint: the total or the anneal may
        # have changed since it was saved.
        model = algorithm.load(
            checkpoint.model_path,
            env=env,
            tensorboard_log=str(tensorboard_dir),
            custom_objects={"learning_rate": learning_rate_schedule(config.algo)},
        )
        with warnings.catch_warnings():
            # A resumed run always starts a new episode, so closing the checkpoint's unfinished
            # one is right; SB3's warning is about continuing that episode, which never happens.
            warnings.filterwarnings("ignore", message=TRUNCATION_WARNING)
            model.load_replay_buffer(checkpoint.buffer_path, truncate_last_traj=True)
        log.restore(checkpoint.meta["log"], checkpoint.step)
        # A new goal sequence: replaying the first episodes' goals would bias the buffer.
        model.set_random_seed(config.algo.resume_seed(checkpoint.step))
    # From the config, not the checkpoint: a resumed run may have changed them.
    set_step_settings(model, config)

    # 4. Callbacks: episode log, checkpoints, validation (of the actor and, if asked, its moving
    # average, restored with the checkpoint), progress bar, clean stop on Ctrl-C.
    average = None
    if config.validation.average_decay is not None:
        average = ActorAverage(config.validation.average_decay)
        saved_average = checkpoint.path / ActorAverage.FILE if checkpoint is not None else None
        if saved_average is not None and saved_average.is_file():
            average.restore(saved_average.read_bytes())
    episodes = EpisodeLogger(log)
    stopper = StopOnSignal(stop_at_step)
    checkpointer = Checkpointer(
        run_dir, config.log.checkpoint_every_steps, config.log.keep_checkpoints, episodes, stopper, average
    )
    validator = Validator(
        run_dir,
        config.env,
        config.validation,
        lambda: log.wall_time_offset_s + episodes.elapsed_s(),
        average,
        export_metadata(config, run_dir),
    )
    if checkpoint is not None:
        validator.log.restore(checkpoint.step)
    bar = ProgressBar(config.algo.total_timesteps, episodes, validator.log, disable=not progress)
    callbacks = CallbackList([stopper, episodes, checkpointer, validator, bar])

    # 5. Learn the remaining steps (none when resuming a finished run).
    remaining = config.algo.total_timesteps - model.num_timesteps
    try:
        if remaining > 0:
            model.learn(
                total_timesteps=remaining,
                callback=callbacks,
                reset_num_timesteps=checkpoint is None,
                tb_log_name="train",
                log_interval=10,
            )
            # 6. Save: a final checkpoint (a stopped run saved its own), the final validation, the
            # model once finished; a validation still running in the background is waited for.
            if stopper.requested is None:
                checkpointer.save()
                if config.validation.every_steps and validator.last_step != model.num_timesteps:
                    validator.validate(final=True)
                tmp = run_dir / "model.tmp.zip"
                model.save(tmp)
                os.replace(tmp, run_dir / FINAL_MODEL)
            validator.wait()
            # SB3 leaves learn()'s logger open: without this its TensorBoard writer thread keeps
            # running in whatever process called train().
            model.logger.close()
    finally:
        validator.close()
    env.close()
    if stopper.requested is not None:
        return TrainResult(run_dir, checkpointer.last_saved_step, False, stopper.requested)
    return TrainResult(run_dir, int(model.num_timesteps), True, None)


def device_summary() -> str:
    """Which JAX backend training runs on (cpu or gpu) and its devices."""
    return f"{jax.default_backend()} ({', '.join(str(d) for d in jax.devices())})"
