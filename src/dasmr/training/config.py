"""Typed configuration of a training run: the algorithm, its networks, HER, schedule, logging.

The task (robot, scene, reward, episode) is :class:`dasmr.envs.EnvConfig`; a :class:`RunConfig`
holds one of each, and every run writes its fully resolved RunConfig to ``config.json``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from dasmr.configio import from_dict, to_dict
from dasmr.envs.config import EnvConfig
from dasmr.envs.goals import sample_goal_near_obstacle
from dasmr.evaluation.goalsets import UNSEEN_SEED

Algorithm = Literal["crossq", "sac"]
GoalStrategy = Literal["future", "final", "episode"]


@dataclass(frozen=True)
class NetworkConfig:
    """Hidden layers of the actor and of each of the two critics."""

    actor_units: tuple[int, ...] = (256, 256)
    """Units of each actor hidden layer (Table I: 2 layers of 256)."""
    critic_units: tuple[int, ...] = (1024, 1024)
    """Units of each critic hidden layer (Table I: 2 layers of 1024)."""
    goal_frame_features: bool = False
    """Let the actor and the critics append seven fixed features to their input, computed from
    the state itself: cos/sin of the heading, the goal and the obstacle in the robot's frame and
    the goal distance (:mod:`dasmr.deploy.input_features`). The state, the reward and the action
    stay the paper's; the networks gain no weights but those of the seven extra inputs. Off: the
    paper's plain MLPs on the state. On in ``fast`` since session 31 (rows 102-103 of
    docs/training.md: kept actors 92 / 98 % and 95 / 97 % on seeds 9527 and 9, against 79 / 88 %
    and 71 / 84 % without)."""
    obstacle_distance_features: bool = False
    """With ``goal_frame_features``, append two more: the distances from the robot centre and
    from the goal to the obstacle centre [m] (the feature set ``goal_frame_obstacle`` of
    :mod:`dasmr.deploy.input_features`). The second names, for a whole episode, the goals beside
    the obstacle, where the kept actors fail most (session 37). Off in every preset (session 38's
    trial: docs/training.md)."""


@dataclass(frozen=True)
class HerConfig:
    """Hindsight Experience Replay (SB3's HerReplayBuffer)."""

    enabled: bool = True
    """Use HER; off, a plain replay buffer (the standard-DRL baseline)."""
    goal_selection_strategy: GoalStrategy = "future"
    """How relabelled goals are picked from the episode (Table I: future)."""
    n_sampled_goal: int = 16
    """Relabelled goals per real transition (Table I: 16), i.e. 16/17 of a batch is relabelled."""
    n_sampled_goal_late: int | None = None
    """Relabelled goals per real transition from ``n_sampled_goal_late_start_fraction`` of the run
    on, in place of ``n_sampled_goal``: it sets the share of each batch relabelled (8: 8/9, twice
    the real goals of 16), not what is stored; null: ``n_sampled_goal`` throughout. Why: 8 goals
    from the start lifted the weak seed 7 (no failure beyond 0.6 m of the obstacle) and cost
    seeds 6 and 9 their first halves (session 45, rows 151-156); this keeps the first half's 16.
    A resumed run may change it (``--set``). 8 from 250k on two forks (session 46, rows 157-158):
    seed 7's second half collapsed (kept actor 64 / 70 % against its control's 79 / 90 %), seed
    9527 level, with more collisions; off in every preset."""
    n_sampled_goal_late_start_fraction: float = 0.5
    """[share of ``algo.total_timesteps``, 0 to 1) Where ``n_sampled_goal_late`` takes over: the
    first update phase at or after this step samples with it."""
    copy_info_dict: bool = True
    """Store infos so relabelled rewards keep the collision and out-of-bounds penalties."""
    relabel_state_goal: bool = False
    """Also relabel the goal entries (X_d) of the 16-number state, not only ``desired_goal``, so
    every relabelled transition shows the networks one goal (off: SB3's behaviour, which learned
    better in docs/training.md's early comparisons, on runs that had barely learned). The ``fast``
    preset with it on, from scratch on four seeds: rows 163-166 of docs/training.md (session 47);
    off in every preset."""
    relabelled_success_terminates: bool = False
    """A relabelled transition whose next centre is within d_th of its new goal is terminal, as the
    env's own (``env.terminate_on_success``); off: SB3 keeps the stored done and bootstraps on."""


@dataclass(frozen=True)
class AlgoConfig:
    """The learning algorithm and its schedule."""

    algorithm: Algorithm = "crossq"
    """"crossq": SAC with the CrossQ overlay (sbx.CrossQ). "sac": plain SAC (sbx.SAC)."""
    total_timesteps: int = 300_000
    """Environment steps of the whole run."""
    learning_rate: float = 3e-4
    """Adam step size of actor and critic (Table I: alpha_A = alpha_C = 3e-4)."""
    learning_rate_final: float | None = None
    """Step size at the run's last step, annealed linearly from ``learning_rate`` over the
    last ``1 - learning_rate_anneal_start_fraction`` of ``total_timesteps`` (the new total after
    ``--total-steps``, which is refused where it would raise the step size again unless the start
    is set too); None keeps ``learning_rate`` throughout (Table I). The entropy
    coefficient's optimiser keeps ``learning_rate``."""
    learning_rate_anneal_start_fraction: float = 0.0
    """[share of ``total_timesteps``, 0 to 1) Where the anneal to ``learning_rate_final``
    begins; the step size is ``learning_rate`` before it. 0: the anneal spans the whole run."""
    buffer_size: int = 1_000_000
    """Replay buffer capacity in transitions."""
    batch_size: int = 256
    """Transitions per gradient step."""
    gamma: float = 0.99
    """Discount factor."""
    gamma_late: float | None = None
    """Discount factor of the update phases from ``gamma_late_start_fraction`` of the run on, in
    place of ``gamma``; null: ``gamma`` throughout. Why: under the sparse reward, reaching a goal
    ``a`` steps away beats never reaching it by ``gamma^a (1/(1-gamma) + 1)``: with 0.995, 27 on a
    scale of -200 at 400 steps, 10 at 600, so the critics hardly tell a long manoeuvre beside the
    obstacle from stopping short (docs/training.md, "What a collision costs"); 0.997 makes those
    100 and 55 on a scale of -333. A larger gamma from the start was worse on the paper task at
    100k steps (rows 7-8), so this raises it only once the run has taken off. A resumed run may
    change it (``--set``). 0.997 from 250k on two forks (session 45, rows 153-154): seed 7's
    critics diverged (final model 18 / 16 %), seed 9527 level with its control; 0.996 on the same
    forks (session 46, rows 159-160): seed 7 collapsed more slowly (final model 63 / 64 %); off in
    every preset."""
    gamma_late_start_fraction: float = 0.5
    """[share of ``total_timesteps``, 0 to 1) Where ``gamma_late`` takes over: the first update
    phase at or after this step uses it."""
    critic_target_pessimism: float = 1.0
    """[0 to 1] CrossQ: how the critics' TD target combines their next-state estimates,
    ``pessimism * min + (1 - pessimism) * mean`` (:mod:`dasmr.training.critic_target`). 1: the
    minimum, SAC's clipped double Q and SBX's CrossQ (the paper's); 0: the mean, for two critics
    half their spread higher. Why: the minimum is biased low and the bias compounds through the
    bootstrap, and the `fast` runs' critics ended 3 to 7 times below the return of never arriving
    (docs/training.md, "The critics' TD target"). 1 in every preset; `fast` sets a late 0.5."""
    critic_target_pessimism_late: float | None = None
    """[0 to 1] CrossQ: the critic-target pessimism from
    ``critic_target_pessimism_late_start_fraction`` of the run on, in place of
    ``critic_target_pessimism``; null: that one throughout. A resumed run may change it
    (``--set``). 0.5 from 250k in `fast` (session 51: forks of six seeds' 250k checkpoints, rows
    189-194 of docs/training.md); 0 from 250k overestimated and fell behind (rows 187-188)."""
    critic_target_pessimism_late_start_fraction: float = 0.5
    """[share of ``total_timesteps``, 0 to 1) Where ``critic_target_pessimism_late`` takes over:
    the first update phase at or after this step uses it."""
    learning_starts: int = 1_000
    """Steps of random actions before the first update; with HER it must exceed one episode."""
    train_freq: int = 1
    """Environment steps between update phases."""
    gradient_steps: int = 1
    """Gradient steps per update phase (update-to-data ratio = gradient_steps / train_freq)."""
    policy_delay: int = 3
    """CrossQ: critic updates per actor update (sbx default)."""
    exploration_hold_steps: int = 1
    """Control steps for which the actor's exploration noise is held (1: fresh Gaussian noise every
    step, SAC's default). Above 1, SBX's held-noise switch (``use_sde``) keeps the same standard
    normal draw for this many steps, from the first step on (random warm-up actions included), so
    the exploration survives the actuators' ramps; it must divide ``train_freq``, since SB3 also
    redraws the noise at the start of every collection phase."""
    warmup_hold_steps: int = 1
    """[control steps] How long each random warm-up action (the first ``learning_starts`` steps,
    drawn uniformly from the action box by SB3) is held before the next is drawn. White noise at
    40 Hz integrates away in the actuators' ramps: redrawn every step it takes the robot a median
    0.40 m from the start in an 800-step episode, held 32 steps 1.57 m (20 episodes,
    ``benchmarks/exploration_reach.py --draw uniform``), so the warm-up's achieved positions,
    which HER relabels as goals, reach farther towards the goal region. 1: SB3's fresh draw every
    step. Only the warm-up: the actor's own exploration noise is ``exploration_hold_steps``. With
    50k warm-up steps held 32, seeds 6 and 10 took off no earlier than without (docs/training.md,
    rows 81-82)."""
    exploration_noise_exponent: float = 0.0
    """Colour of the actor's exploration noise: beta of its (1/f)^beta power spectrum, one
    unit-variance sequence per training episode (``colorednoise``) in place of a fresh standard
    normal draw per step. 0: white, SAC's own; 1: pink, the default that Eberhard et al. ("Pink
    Noise Is All You Need", ICLR 2023) found best across tasks; 2: red (Brownian). Only the
    behaviour changes: the actor's distribution, its log-probabilities and every update stay
    SAC's. Why: white noise at 40 Hz integrates away in the actuators' ramps, while the
    low-frequency content of coloured noise survives them (``benchmarks/exploration_reach.py
    --exponent``: median farthest reach of an 800-step episode 0.37 m white, 1.16 m at 0.5,
    2.14 m pink, 3.09 m red). Needs ``numpy_exploration`` and no ``exploration_hold_steps``.
    1 in the ``fast`` preset (session 27, docs/training.md rows 85-88), 0 in the others."""
    exploration_noise_end_fraction: float = 1.0
    """[share of ``total_timesteps``, 0 to 1] Where the coloured noise ends: episodes that start
    at or after this step sample white noise (a fresh draw per step), those before keep their
    sequence to their end. 1: coloured throughout. Why: the slow noise that gets a run to take off
    may blur the precise driving that its second half refines. Only with
    ``exploration_noise_exponent`` > 0; a resumed run may change it (``--set``)."""
    numpy_exploration: bool = True
    """Draw the stochastic exploration actions from a numpy copy of the actor: the squashed
    Gaussian SBX samples, from a numpy generator, about 0.4 ms per environment step cheaper on a
    CPU (:mod:`dasmr.training.exploration`). false: SBX's own JAX sampler. Held noise
    (``exploration_hold_steps`` > 1) always uses SBX's."""
    greedy_episode_share: float = 0.0
    """[probability, 0 to 1) Share of the training episodes (after ``learning_starts``) that act
    greedily: each episode is drawn to do so with this probability, and its actions are then the
    actor's mode, the deterministic action that validation and evaluation roll out, instead of
    samples. Why: the deterministic actor drives into states the exploring one hardly visits (a
    standing robot whose speed action flips sign every step, docs/training.md), where the replay
    buffer holds nothing to train it on. 0: SAC's sampled actions throughout. A resumed run may
    change it (``--set``); the training SR in progress.csv counts these episodes too."""
    greedy_episode_start_fraction: float = 0.0
    """[share of ``total_timesteps``, 0 to 1) Where the greedy episodes begin: only episodes that
    start at or after this step may be drawn greedy (``greedy_episode_share``). 0: from the
    first learned step on. Row 71 of docs/training.md had them from the run's second half (0.5)."""
    ent_coef: str = "auto"
    """Entropy coefficient, "auto" to learn it, or a number as text ("0.1")."""
    target_entropy: str = "auto"
    """Entropy the learned coefficient steers the stochastic actor to [nats]: "auto" is SBX's
    -(action dimensions) = -2, or a number as text ("-6"); lower means less exploration noise, so
    the behaviour the critics learn from is closer to the deterministic actor that is evaluated."""
    target_entropy_late: float | None = None
    """[nats] The entropy target from ``target_entropy_late_start_fraction`` of the run on, in
    place of ``target_entropy``; null: ``target_entropy`` throughout. Why: in the second half of
    a `fast` run the learned coefficient climbs (0.02 to 0.06, rows 94-95 of docs/training.md),
    holding the stochastic actor noisier than it would be, while what is evaluated is its
    deterministic mode; a lower late target ("-4") lets it sharpen once the run has taken off,
    where a lower target from the start held some seeds' take-off back (rows 19-24). Needs a
    learned ``ent_coef``; a resumed run may change it (``--set``). -4 from 250k on three seeds
    (session 30, rows 99-101): kept actors 0.7 / 1.0 points above -2, inside the noise; off in
    every preset."""
    target_entropy_late_start_fraction: float = 0.5
    """[share of ``total_timesteps``, 0 to 1) Where ``target_entropy_late`` takes over: the
    first update phase at or after this step uses it."""
    seed: int = 9527
    """Seed of the algorithm and of the env's goal sequence (the paper's training seed)."""
    resume_draw: int = 0
    """Which draw of its random streams a resumed run continues with (>= 0): a resume reseeds
    the exploration noise, the greedy episodes, the env and the training goals from ``seed`` and
    the checkpoint's step (:meth:`resume_seed`), and a draw above 0 mixes itself in, so forks of
    one checkpoint given different draws train their remaining steps as independent draws (a
    run on one core otherwise replays step for step; ``dasmr reproduce --draws``)."""

    def resume_seed(self, step: int) -> int:
        """The seed of the run's random streams when it resumes at environment step ``step``:
        ``seed + step`` for draw 0 (as before draws existed, so old runs resume as they did),
        else a 32-bit seed drawn from both and the draw."""
        if self.resume_draw == 0:
            return self.seed + step
        return int(np.random.SeedSequence([self.seed + step, self.resume_draw]).generate_state(1)[0])


@dataclass(frozen=True)
class TrainingGoalConfig:
    """Which goals the training episodes get. Validation and evaluation always draw theirs from
    the whole goal region, and the env's own goal sequence (the seen goals) is left as it is: an
    episode given a goal here draws none from it."""

    near_obstacle_share: float = 0.0
    """[probability, 0 to 1] Share of the training episodes, from ``near_obstacle_start_fraction``
    of the run on, whose goal is drawn uniformly from the reachable goals within
    ``near_obstacle_radius_m`` of the obstacle centre instead of from the whole goal region. Why:
    the kept actors fail most goals of the band beside the obstacle (docs/training.md, "Where the
    kept actors fail"), which is 6 % of the goal region, so 6 % of the episodes and of the
    relabelled goals. 0: the paper's uniform goals throughout. A resumed run may change it
    (``--set``)."""
    near_obstacle_radius_m: float = 0.6
    """[m] Outer radius of that band around the obstacle centre; its inner radius is the env's
    ``goal_exclusion_radius_m`` (0.4265 m for the paper's scene)."""
    near_obstacle_start_fraction: float = 0.0
    """[share of ``total_timesteps``, 0 to 1) Where those goals begin: only episodes that start
    at or after this step may be given one."""


@dataclass(frozen=True)
class LogConfig:
    """What the run records and how often."""

    log_every_episodes: int = 10
    """Write a row of the training CSV every this many episodes (the paper: 10)."""
    window_episodes: int = 100
    """Sliding window of the logged mean reward and success rate (the paper: 100)."""
    checkpoint_every_steps: int = 25_000
    """Save model and replay buffer every this many steps."""
    keep_checkpoints: int = 2
    """Newest checkpoints kept on disk (older ones are deleted once a newer one is complete)."""


VALIDATION_SEED = 777
"""Default seed of the validation goal set: neither a training seed of the docs' runs (9527, 1-4)
nor the unseen test set's (2024)."""


@dataclass(frozen=True)
class ValidationConfig:
    """Periodic evaluation of the deterministic actor on held-out goals, keeping the best model.

    Success swings by tens of points between checkpoints while the final error stays flat
    (docs/training.md), so the run keeps the actor that did best on goals that are neither the
    training goals (seen) nor the test goals (unseen): ``best_model.zip``.
    """

    every_steps: int = 25_000
    """Validate once in every window of this many environment steps (at its first rollout: 25k,
    50k, ..., also across a resume) and at the end; 0 turns validation off."""
    start_fraction: float = 0.0
    """Validate only the windows that begin at or after this share of ``algo.total_timesteps``
    (0.5: those of the run's second half, and the end); 0 validates throughout. The kept actors
    of the ``fast`` runs all came from 375k-475k of 500k, while the first half's validations,
    whose failing episodes run to the step limit, were the worker's longest (docs/training.md,
    rows 104 and 107). A resume with a new total moves the start with it."""
    episodes: int = 50
    """Validation goals, one episode each, the same goals every time."""
    goal_seed: int = VALIDATION_SEED
    """Seed of the validation goal sequence; must differ from ``algo.seed`` (the seen goals) and
    from the unseen test seed (2024), or the selection would peek at a reported goal set."""
    in_background: bool = True
    """Roll the validation episodes out in a worker process while training goes on (on a second
    core), instead of pausing training: a late validation paused a 2-core `fast` run ~8 s
    (benchmarks/validation_overlap.py, docs/benchmarks.md), 1.8 s with the worker.
    The rows and the best model are the same either way; the model is snapshotted when its
    validation starts and kept as ``best_model.zip`` if its row wins."""
    average_decay: float | None = None
    """Also validate an exponential moving average of the actor (its weights and BatchRenorm
    statistics; :mod:`dasmr.training.averaging`), with this weight kept per gradient step
    (0.9998: a horizon of about 5,000 updates). Each validation then writes a row for the current
    actor and one for the average (column ``actor``), and either may become ``best_model.zip``;
    training itself is unchanged. null: the current actor only."""
    average_start_fraction: float = 0.0
    """Validate the average only at validations from this share of ``algo.total_timesteps`` on
    (0.5: the second half of the run; a resume with a new total moves the start with it); it is
    folded from the first update, so it has its full horizon by then. Early validations of a
    run score little and their failing episodes run to the step limit, so skipping the average
    there saves its longest rollouts. Ignored when ``average_decay`` is null."""
    keep_policies: bool = False
    """Also write every validated actor's policy-only export (the ``dasmr export`` npz, about
    0.27 MB for ``fast``'s actor) to ``validated_policies/<step>-<actor>.npz`` when its
    validation starts, so that the selection can be studied afterwards on more goals
    (``benchmarks/selection.py``) or another actor evaluated by hand (``dasmr evaluate --policy
    FILE``). Training is unchanged by it."""


@dataclass(frozen=True)
class RunConfig:
    """A whole training run: the task, the algorithm, HER, the networks and the logging."""

    env: EnvConfig = field(default_factory=EnvConfig)
    """The task the policy is trained on (robot, scene, goals, reward, episode)."""
    algo: AlgoConfig = field(default_factory=AlgoConfig)
    """Algorithm, optimiser and schedule."""
    her: HerConfig = field(default_factory=HerConfig)
    """Hindsight Experience Replay."""
    networks: NetworkConfig = field(default_factory=NetworkConfig)
    """Actor and critic sizes."""
    log: LogConfig = field(default_factory=LogConfig)
    """Monitoring and checkpoints."""
    validation: ValidationConfig = field(default_factory=ValidationConfig)
    """Held-out evaluation during training and best-model selection."""
    training_goals: TrainingGoalConfig = field(default_factory=TrainingGoalConfig)
    """Where the training episodes' goals come from."""

    def __post_init__(self) -> None:
        validate(self)


def validate(config: RunConfig) -> None:
    """Refuse impossible settings before any work starts, naming the field."""
    a = config.algo
    positive_ints = {
        "algo.total_timesteps": a.total_timesteps,
        "algo.buffer_size": a.buffer_size,
        "algo.batch_size": a.batch_size,
        "algo.train_freq": a.train_freq,
        "algo.gradient_steps": a.gradient_steps,
        "algo.policy_delay": a.policy_delay,
        "algo.exploration_hold_steps": a.exploration_hold_steps,
        "algo.warmup_hold_steps": a.warmup_hold_steps,
        "her.n_sampled_goal": config.her.n_sampled_goal,
        "log.log_every_episodes": config.log.log_every_episodes,
        "log.window_episodes": config.log.window_episodes,
        "log.checkpoint_every_steps": config.log.checkpoint_every_steps,
        "log.keep_checkpoints": config.log.keep_checkpoints,
        "validation.episodes": config.validation.episodes,
    }
    for name, value in positive_ints.items():
        if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
            raise ValueError(f"{name} must be a positive integer, got {value!r}")
    _validate_validation(config)
    if isinstance(a.resume_draw, bool) or not isinstance(a.resume_draw, int) or a.resume_draw < 0:
        raise ValueError(f"algo.resume_draw must be an integer >= 0, got {a.resume_draw!r}")
    if a.algorithm not in ("crossq", "sac"):
        raise ValueError(f"algo.algorithm must be 'crossq' or 'sac', got {a.algorithm!r}")
    if not (math.isfinite(a.learning_rate) and a.learning_rate > 0):
        raise ValueError(f"algo.learning_rate must be positive, got {a.learning_rate}")
    final = a.learning_rate_final
    if final is not None and not (math.isfinite(final) and final > 0):
        raise ValueError(f"algo.learning_rate_final must be positive (or null: constant), got {final}")
    _require_share("algo.learning_rate_anneal_start_fraction", a.learning_rate_anneal_start_fraction)
    _require_share("algo.greedy_episode_share", a.greedy_episode_share, "a share of the episodes; 0: none")
    _require_share("algo.greedy_episode_start_fraction", a.greedy_episode_start_fraction)
    if a.learning_rate_anneal_start_fraction and final is None:
        raise ValueError(
            "algo.learning_rate_anneal_start_fraction needs algo.learning_rate_final (the rate it anneals to)"
        )
    if not 0.0 < a.gamma <= 1.0:
        raise ValueError(f"algo.gamma must lie in (0, 1], got {a.gamma}")
    _require_share("algo.gamma_late_start_fraction", a.gamma_late_start_fraction)
    late_gamma = a.gamma_late
    if late_gamma is not None and (
        isinstance(late_gamma, bool) or not isinstance(late_gamma, int | float) or not 0.0 < late_gamma <= 1.0
    ):
        raise ValueError(f"algo.gamma_late must be a discount factor in (0, 1] or null, got {late_gamma!r}")
    _validate_critic_target(a)
    if a.learning_starts < 0:
        raise ValueError(f"algo.learning_starts must be >= 0, got {a.learning_starts}")
    _validate_her_late(config.her)
    _validate_training_goals(config)
    if config.networks.obstacle_distance_features and not config.networks.goal_frame_features:
        raise ValueError(
            "networks.obstacle_distance_features extends the goal-frame features: set "
            "networks.goal_frame_features=true as well"
        )
    if config.her.relabelled_success_terminates and not config.env.terminate_on_success:
        raise ValueError(
            "her.relabelled_success_terminates needs env.terminate_on_success=true "
            "(relabelled transitions end where the env's own episodes end)"
        )
    if a.train_freq % a.exploration_hold_steps:
        raise ValueError(
            f"algo.exploration_hold_steps ({a.exploration_hold_steps}) must divide algo.train_freq "
            f"({a.train_freq}): the noise is redrawn at every collection phase anyway"
        )
    if a.warmup_hold_steps > 1 and a.exploration_hold_steps > 1:
        raise ValueError(
            "algo.warmup_hold_steps applies to SB3's uniform warm-up actions; with "
            "algo.exploration_hold_steps > 1 the warm-up already holds the actor's noise: set one of them"
        )
    beta = a.exploration_noise_exponent
    if not (math.isfinite(beta) and beta >= 0):
        raise ValueError(f"algo.exploration_noise_exponent must be >= 0 (0: white noise), got {beta}")
    end = a.exploration_noise_end_fraction
    _require_share("algo.exploration_noise_end_fraction", end, "share of the run; 1: never", one_allowed=True)
    if end < 1 and beta == 0:
        raise ValueError(
            "algo.exploration_noise_end_fraction ends coloured noise, but algo.exploration_noise_exponent "
            "is 0 (white): set the exponent (1: pink) or leave the end fraction at 1"
        )
    if beta > 0 and (a.exploration_hold_steps > 1 or not a.numpy_exploration):
        raise ValueError(
            "algo.exploration_noise_exponent colours the numpy sampler's noise: it needs "
            "algo.numpy_exploration=true and algo.exploration_hold_steps=1 (SBX's held noise replaces it); "
            "for held noise or SBX's sampler set algo.exploration_noise_exponent=0 and "
            "algo.exploration_noise_end_fraction=1 too (fast sets 1 and 0.5)"
        )
    if a.batch_size > a.buffer_size:
        raise ValueError(f"algo.batch_size ({a.batch_size}) exceeds algo.buffer_size ({a.buffer_size})")
    _require_auto_or_number("algo.ent_coef", a.ent_coef, initial_value_allowed=True)
    _require_auto_or_number("algo.target_entropy", a.target_entropy, initial_value_allowed=False)
    _require_share("algo.target_entropy_late_start_fraction", a.target_entropy_late_start_fraction)
    late = a.target_entropy_late
    if late is not None:
        if isinstance(late, bool) or not isinstance(late, int | float) or not math.isfinite(late):
            raise ValueError(f"algo.target_entropy_late must be a number [nats] or null, got {late!r}")
        if not a.ent_coef.startswith("auto"):
            raise ValueError(
                f"algo.target_entropy_late steers a learned entropy coefficient, but algo.ent_coef is "
                f"fixed ({a.ent_coef}): set algo.ent_coef=auto or leave algo.target_entropy_late null"
            )
    episode = config.env.max_episode_steps
    if config.her.enabled and a.learning_starts <= episode:
        raise ValueError(
            f"algo.learning_starts ({a.learning_starts}) must exceed one episode "
            f"(env.max_episode_steps = {episode}) with HER: HER samples only from finished episodes"
        )
    if config.her.goal_selection_strategy not in ("future", "final", "episode"):
        raise ValueError(
            "her.goal_selection_strategy must be 'future', 'final' or 'episode', "
            f"got {config.her.goal_selection_strategy!r}"
        )
    for name, units in (
        ("networks.actor_units", config.networks.actor_units),
        ("networks.critic_units", config.networks.critic_units),
    ):
        if not units or any(isinstance(u, bool) or not isinstance(u, int) or u <= 0 for u in units):
            raise ValueError(f"{name} must be a non-empty list of positive integers, got {units!r}")


def _validate_validation(config: RunConfig) -> None:
    v = config.validation
    if isinstance(v.every_steps, bool) or not isinstance(v.every_steps, int) or v.every_steps < 0:
        raise ValueError(f"validation.every_steps must be an integer >= 0 (0: off), got {v.every_steps!r}")
    if v.goal_seed in (config.algo.seed, UNSEEN_SEED):
        which = "algo.seed (the seen goals)" if v.goal_seed == config.algo.seed else "the unseen goals' seed"
        raise ValueError(
            f"validation.goal_seed ({v.goal_seed}) equals {which}: choosing the best model on a "
            "goal set that is reported would flatter it; pick another seed"
        )
    decay = v.average_decay
    numeric = isinstance(decay, int | float) and not isinstance(decay, bool)
    if decay is not None and not (numeric and 0 < decay < 1):
        raise ValueError(
            f"validation.average_decay must be a number in (0, 1), e.g. 0.9998, or null (off), got {decay!r}"
        )
    _require_share("validation.start_fraction", v.start_fraction)
    _require_share("validation.average_start_fraction", v.average_start_fraction)
    if decay is not None and v.every_steps == 0:
        raise ValueError(
            "validation.average_decay keeps an average of the actor for validation, which is off "
            "(validation.every_steps = 0): set every_steps, or average_decay to null"
        )


def _validate_her_late(her: HerConfig) -> None:
    _require_share("her.n_sampled_goal_late_start_fraction", her.n_sampled_goal_late_start_fraction)
    late = her.n_sampled_goal_late
    if late is None:
        return
    if isinstance(late, bool) or not isinstance(late, int) or late <= 0:
        raise ValueError(f"her.n_sampled_goal_late must be a positive integer or null (off), got {late!r}")
    if not her.enabled:
        raise ValueError("her.n_sampled_goal_late changes HER's sampling, which is off (her.enabled=false)")


def _validate_critic_target(a: AlgoConfig) -> None:
    meaning = "the weight of the critics' minimum in their TD target; 1: SBX's minimum, 0: their mean"
    name = "algo.critic_target_pessimism"
    _require_share(name, a.critic_target_pessimism, meaning, one_allowed=True)
    _require_share(f"{name}_late_start_fraction", a.critic_target_pessimism_late_start_fraction)
    late = a.critic_target_pessimism_late
    if late is not None:
        _require_share(f"{name}_late", late, meaning, one_allowed=True)
    if a.algorithm != "crossq" and (a.critic_target_pessimism != 1 or late is not None):
        raise ValueError(
            "algo.critic_target_pessimism and algo.critic_target_pessimism_late blend CrossQ's critic "
            "target; plain SAC bootstraps from its target networks' minimum: leave them at 1 and null, "
            "or set algo.algorithm=crossq"
        )


def _validate_training_goals(config: RunConfig) -> None:
    g = config.training_goals
    share_meaning = "a share of the episodes; 0: none, 1: all"
    _require_share(
        "training_goals.near_obstacle_share", g.near_obstacle_share, share_meaning, one_allowed=True
    )
    _require_share("training_goals.near_obstacle_start_fraction", g.near_obstacle_start_fraction)
    radius, exclusion = g.near_obstacle_radius_m, config.env.goal_exclusion_radius_m
    if not (math.isfinite(radius) and radius > exclusion):
        raise ValueError(
            f"training_goals.near_obstacle_radius_m must exceed the env's goal exclusion radius "
            f"{exclusion:.3f} m (no goal lies closer to the obstacle), got {radius}"
        )
    if g.near_obstacle_share > 0:
        try:
            sample_goal_near_obstacle(config.env, np.random.default_rng(0), radius)
        except ValueError as error:  # no goal lies there: say how to go on, fast draws them by default
            raise ValueError(
                f"{error} (training_goals.near_obstacle_radius_m), or set "
                "training_goals.near_obstacle_share=0 for uniform training goals"
            ) from error


def _require_share(
    name: str, value: object, meaning: str = "a share of the run; 0: its start", *, one_allowed: bool = False
) -> None:
    """``value`` is a share (by default of the run's total steps): a number in [0, 1), or in
    [0, 1] where ``one_allowed``."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        inside = False
    else:
        inside = 0 <= value <= 1 if one_allowed else 0 <= value < 1
    if not inside:
        raise ValueError(f"{name} must lie in [0, {'1]' if one_allowed else '1)'} ({meaning}), got {value!r}")


def _require_auto_or_number(name: str, value: str, *, initial_value_allowed: bool) -> None:
    """``value`` is "auto", a number as text, or (SB3's ent_coef only) "auto_<initial value>"."""
    if value == "auto" or (initial_value_allowed and value.startswith("auto_")):
        return
    try:
        float(value)
    except ValueError:
        raise ValueError(f"{name} must be 'auto' or a number, got {value!r}") from None


def auto_or_number(value: str) -> str | float:
    """A validated "auto..." setting as SBX takes it: the text itself, or the number it holds."""
    return value if value.startswith("auto") else float(value)


# -- overrides --------------------------------------------------------------------------------


def apply_overrides(config: RunConfig, overrides: list[str]) -> RunConfig:
    """Apply ``section.field=value`` overrides (value in JSON: 0.2, true, [512, 512], "sac")."""
    data = to_dict(config)
    for item in overrides:
        path, sep, raw = item.partition("=")
        if not sep or not path:
            raise ValueError(f"override {item!r} must look like section.field=value")
        try:
            value = json.loads(raw)
        except json.JSONDecodeError:
            value = raw  # bare words: sac, future
        node = data
        keys = path.split(".")
        for key in keys[:-1]:
            if not isinstance(node.get(key), dict):
                raise ValueError(f"unknown config section {path!r} in override {item!r}")
            node = node[key]
        if keys[-1] not in node or isinstance(node[keys[-1]], dict):
            raise ValueError(f"unknown config field {path!r} in override {item!r}")
        node[keys[-1]] = value
    return from_dict(RunConfig, data)
