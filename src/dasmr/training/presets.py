"""Named training presets.

* ``paper``: Table I and Section IV of the paper exactly (SBX CrossQ + HER, 300k steps).
* ``fast``: the paper's method (CrossQ + HER, same reward, state and action) tuned for a CPU
  budget; every setting it changes, and why, is in :func:`fast` and docs/training.md.
* ``baseline``: the paper's "standard DRL" comparison: plain SAC, no HER, dense reward (minus the
  distance to the goal plus the same safety penalties), the same networks and budget.
* ``smoke``: a few hundred steps with small networks and short episodes, for tests.
"""

from __future__ import annotations

from dataclasses import replace

from dasmr.envs.config import EnvConfig
from dasmr.training.config import (
    AlgoConfig,
    HerConfig,
    LogConfig,
    NetworkConfig,
    RunConfig,
    TrainingGoalConfig,
    ValidationConfig,
)


def paper() -> RunConfig:
    """Table I: 2x256 actor, 2x1024 critics, lr 3e-4, buffer 1e6, batch 256, gamma 0.99,
    HER future with 16 goals, d_th 0.15 m, seed 9527, 300,000 steps.

    learning_starts = 1000: HER samples goals from finished episodes only, so the first update
    must come after the first episode can have ended (800 steps at most); 1000 adds a margin.
    """
    return RunConfig()


def fast() -> RunConfig:
    """The paper's method on a 2-core CPU budget: 500,000 steps at half an update per step, on
    batches of 128.

    Changes to :func:`paper`, each measured in docs/training.md's lever study:

    * critics 2x256 instead of 2x1024: a quarter of the update cost (8.9 vs 58 ms per update).
    * gamma 0.995 instead of 0.99: at 40 Hz a goal is 200-500 steps away; 0.995 tripled the
      success rate at 100k steps against 0.99 (0.998 was worse).
    * relabelled transitions that reach their new goal are terminal, as the env's own episodes
      are (``her.relabelled_success_terminates``).
    * half an update per environment step, in blocks (train_freq 16, gradient_steps 8): twice the
      steps per second of one update per step, so more of the budget goes to experience.
    * an actor update at every critic update (policy_delay 1, SBX's default is 3): with half the
      critic updates the actor would otherwise get a sixth of an update per step.
    * 500,000 steps instead of 300,000; the run keeps its best validated actor (best_model.zip).
      Four seeds trained on from 400k to 500k gained 9-10 points on average (docs/training.md,
      rows 37 and 39-41).
    * the step size annealed linearly from 3e-4 to 3e-5 over the last fifth of the run (400k to
      500k): on four resumed runs the same best validated actors on average and final models as
      good as them (+6 points over the constant rate's final models; rows 43-46). From scratch
      (rows 49-51) the final models fell 5-15 points below the best validated ones, so the run's
      ``best_model.zip`` is the one to use.
    * a moving average of the actor (weights and BatchRenorm statistics, 0.9998 per update: about
      10,000 steps) validated beside it, either kept as ``best_model.zip``
      (``validation.average_decay``; training unchanged): on two seeds, whose current actors'
      validations are the session-12 runs' to the digit, it validated higher at 14 of 22
      validations from 250k on; its best reached 94 / 95 % (seed 5, against 84 / 89 %) and
      56 / 65 % (seed 6, against 59 / 61 %) on the seen / unseen goals (rows 60-61). It is
      validated from 250k on only (``validation.average_start_fraction``): the best models of rows
      60-62 came from 425-475k, and validating it throughout made a timed run 46.3 min (row 62).
    * from 250k on, 30 % of the training episodes act greedily, with the actor's deterministic
      action (``algo.greedy_episode_share``, ``algo.greedy_episode_start_fraction``), so the
      states the evaluated actor drives into reach the replay buffer: on seeds 9, 7 and 5 the
      kept actors tested at 75 / 82, 88 / 92 and 98 / 98 % against 72 / 80, 80 / 86 and 94 / 95 %
      without (rows 67 / 71, 62 / 72, 60 / 73); seed 8 at 96 / 100 % against 76 / 81 % (rows
      63 / 74). Seed 6 (row 75) never took off in the first half, which they leave as it was,
      and tested at 29 / 25 % (56 / 65 % without, row 61): over the five seeds the median kept
      actor rose from 76 / 81 % to 88 / 92 %, the mean stayed level (77.2 / 79.4 % against
      75.6 / 81.4 %). From the run's start they lowered two of five seeds (rows 65-70), with a
      slow first half.
    * pink exploration noise (``algo.exploration_noise_exponent`` 1): each training episode's
      sampling noise is one (1/f) Gaussian sequence instead of a fresh draw per step, whose slow
      content survives the actuators' ramps (2.14 m reached per episode against 0.37 m). The
      preset's weak seeds never took off in the first half, driving one route for every goal;
      with pink noise seed 6's kept actor tested at 80 / 77 % (29 / 25 % without, row 75) and
      seed 10's at 88 / 96 %, while the strong seeds 5 and 8 gave up a little (91 / 95 % and
      91 / 94 % against 98 / 98 % and 96 / 100 %): on seeds 6, 5 and 8 the mean rose from
      74.3 / 74.3 % to 87.3 / 88.7 %, no collisions on any of the four (rows 85-88). Over the
      five seeds 9, 7, 5, 8, 6 the kept actors average 84.2 / 87.8 % against 77.2 / 79.4 %,
      though 4.0 / 2.5 points lower on the four seeds that took off under white noise too
      (rows 89-90).
    * goal-frame input features (``networks.goal_frame_features``): actor and critics append the
      goal and the obstacle in the robot's frame, the goal distance and cos/sin of the heading,
      computed from the state, to their input. On seeds 9527, 9, 7 and 6 the kept actors tested
      at 92 / 98, 95 / 97, 94 / 98 and 80 / 85 % (mean 90.25 / 94.5 %, SPL 0.81 / 0.87) against
      79 / 88, 71 / 84, 88 / 89 and 80 / 77 % without (rows 102-105 against 91, 89, 90, 85). The
      three strong seeds validated at 92-94 % from 425k on, where the runs without swung between
      40 and 80 %. Seed 7, run as the main job alone on both cores, trained in 48.1 min (row 104).
    * validation every 50k steps in the run's second half only (``validation.every_steps``,
      ``validation.start_fraction``; training unchanged): the four seeds' kept actors all came
      from 375k-475k, while the validation worker, which slows training by about half its own
      time, spent 46 % of its 557k steps on the first half's passes (seed 7, row 104;
      ``benchmarks/validation_schedule.py``). Six windows of both actors instead of 20 of the
      current actor and 11 of the average: 30 % of the steps. On seeds 9527, 7, 6 and 9 the
      actors kept so test at 93 / 96, 94 / 99, 87 / 92 and 94 / 98 % (mean 92.0 / 96.25 %;
      92 / 98, 94 / 98, 80 / 85, 95 / 97 % before: 90.25 / 94.5 %; rows 107-108). Timed alone as
      the main job (seed 9527, row 109): 50.1 min, of which the first 250k steps, validating
      nothing, ran at 174 steps/s: the schedule cannot bring 500k steps under 47.9 min there.
    * batches of 128 transitions instead of 256 (``algo.batch_size``): at this width the batch,
      not the networks, sets an update's cost, and halving it makes a step 1.39x cheaper
      (``benchmarks/presets.py``). Timed alone as the main job, seeds 9527 and 7 trained in
      40.3 and 42.3 min (rows 111-112) against 50.1 and 48.1 min for batch 256 (rows 109, 104).
      On seeds 9527, 7 and 6 the kept actors test at 91 / 95, 93 / 93 and 91 / 91 % (mean
      91.7 / 93.0 %) against 93 / 96, 94 / 99 and 87 / 92 % with batch 256 (91.3 / 95.7 %;
      rows 111-113); seed 9 at 95 / 99 % against 94 / 98 % (row 114): over the four seeds
      92.5 / 94.5 % against 92.0 / 96.25 %.
    * white exploration noise from 250k on (``algo.exploration_noise_end_fraction`` 0.5): the
      first half, where pink noise gets the run to take off, is unchanged, and the second half
      samples a fresh Gaussian per step. Forks of one 250k checkpoint, one continued pink and one
      white, side by side: seeds 7 and 9527 of this preset kept 90 / 97 and 95 / 99 % white
      against 86 / 96 and 93 / 98 % pink (rows 126 and 129, 130-131 of docs/training.md); with
      the session-28 preset's seeds 9527, 5 and 8 (rows 92-97) white is level or ahead on the seen
      goals in all five pairs, +1.8 / +1.2 points on average.
    * from 250k on, a tenth of the training episodes get a goal within 0.6 m of the obstacle
      centre (``training_goals.near_obstacle_share`` 0.1, ``near_obstacle_start_fraction`` 0.5)
      instead of one from the whole goal region, where about 6 % lie: the band beside the
      obstacle and the goals straight behind it, where the shortest route changes direction, are
      where the kept actors failed. Forks of the preset's 250k checkpoints on seeds 7, 9527, 6
      and 9, each paired with a control continued as the preset was, kept 94 / 93, 92 / 96,
      96 / 98 and 96 / 97 % against 79 / 90, 91 / 99, 91 / 98 and 96 / 97 % (mean 94.5 / 96.0
      against 89.25 / 96.0 %; rows 167-168 and 169-172 of docs/training.md); the goals behind
      the obstacle failed 14 of 110 times against 36. Seed 7's fork collapsed after its kept
      actor (300k): its final model tests at 41 / 45 %, so ``best_model.zip`` is the one to use.
      Seed 5's main job (row 173) kept 78 / 83 % after a weak first half, its control 88 / 82 %
      (row 174). With seeds 8, 10, 11 and 12 from scratch and their controls (rows 175-182),
      nine pairs give 90.4 / 93.6 % against 89.1 / 93.6 %, collisions 1.2 / 0.4 % against
      1.4 / 1.2 %, and 53 failures behind the obstacle against 69: the setting stays for the
      collisions and the goals behind the obstacle; its gain in SR is within the seeds' spread.
    * from 250k on, the critics' TD targets bootstrap from the midpoint of their minimum and mean
      (``algo.critic_target_pessimism_late`` 0.5) instead of the minimum: the minimum is biased
      low and the bias compounds through the bootstrap, so by 500k the preset's critics sat 3-7
      times below the return of never arriving, the weakest runs lowest, with the entropy
      coefficient climbing to 0.2. Forks of the preset's 250k checkpoints on seeds 10, 5, 11, 12,
      13 and 14 kept 89 / 94, 90 / 97, 89 / 94, 91 / 97, 76 / 77 and 92 / 94 % against the runs'
      own second halves' 77 / 87, 78 / 83, 90 / 92, 93 / 98, 72 / 74 and 94 / 95 % (mean
      87.8 / 92.2 against 84.0 / 88.2 %, SPL 0.78 / 0.83 against 0.75 / 0.81; rows 189-194 of
      docs/training.md), their critics at 1.1-1.5 times the level of never arriving at 500k and
      the coefficient at 0.01-0.03. Collisions rose, 2.7 / 2.0 % against 1.5 / 0.8 %, most of it
      seed 13's (8 / 8 %), whose first half never took off. The critics' mean (0) overestimates:
      its forks of seeds 10 and 5 fell 12-66 points behind by 350k and were stopped (rows
      187-188). The midpoint from the run's start instead (``algo.critic_target_pessimism`` 0.5)
      kept 63 / 70, 87 / 92, 90 / 95 and 93 / 98 % on seeds 15, 16, 13 and 14, but seed 9527's
      main job never took off (6 / 14 % validated at 250k) and kept 38 / 41 % where the preset's
      kept 93 / 96 %: 74.2 / 79.2 % over the five seeds against 81.0 / 82.8 % for their runs of
      the minimum in the first half (rows 195-202): not adopted.

    One run of it keeps 81.4 / 85.0 % on average (five seeds, rows 195-197, 203-204), since a
    first half sometimes never takes off. Three seeds side by side to 250k, the best validated
    there trained on alone (``dasmr reproduce --seeds A B C --select-at 250000``, the README's
    main job), kept 94 / 98, 95 / 96, 97 / 98, 95 / 97, 95 / 97, 92 / 95, 87 / 90, 97 / 98 and
    95 / 97 % in 38:50-43:51 on two cores (rows 213-239): 94.1 / 96.2 %, SPL 0.835 / 0.878,
    collisions 0.9 / 0.6 % on average (95.2 / 97.2 % over the first five). The last two ran
    validating on 100 goals (97 / 98 and 96 / 97 %, in 43:21 and 41:59) and count with the actors
    these 50 keep on the same runs; over eight picks 100 goals keep 95.7 % against 95.1 %, one
    pick carrying the gain: not adopted (docs/training.md, "The main job validating on 100 goals").
    """
    return RunConfig(
        algo=AlgoConfig(
            total_timesteps=500_000,
            gamma=0.995,
            train_freq=16,
            gradient_steps=8,
            batch_size=128,
            policy_delay=1,
            learning_rate_final=3e-5,
            learning_rate_anneal_start_fraction=0.8,
            greedy_episode_share=0.3,
            greedy_episode_start_fraction=0.5,
            exploration_noise_exponent=1.0,
            exploration_noise_end_fraction=0.5,
            critic_target_pessimism_late=0.5,
        ),
        her=HerConfig(relabelled_success_terminates=True),
        networks=NetworkConfig(critic_units=(256, 256), goal_frame_features=True),
        training_goals=TrainingGoalConfig(near_obstacle_share=0.1, near_obstacle_start_fraction=0.5),
        validation=ValidationConfig(
            every_steps=50_000, start_fraction=0.5, average_decay=0.9998, average_start_fraction=0.5
        ),
    )


def baseline() -> RunConfig:
    """Plain SAC on the dense reward, no HER; otherwise as :func:`paper`."""
    return RunConfig(
        env=EnvConfig(reward_type="dense"),
        algo=AlgoConfig(algorithm="sac"),
        her=HerConfig(enabled=False),
    )


def smoke() -> RunConfig:
    """Seconds-long run of the whole pipeline: 600 steps, 100-step episodes, tiny networks,
    validation on 3 goals every 300 steps."""
    return RunConfig(
        env=EnvConfig(max_episode_steps=100),
        algo=AlgoConfig(total_timesteps=600, learning_starts=200, buffer_size=10_000, batch_size=64),
        networks=NetworkConfig(actor_units=(32, 32), critic_units=(64, 64)),
        log=LogConfig(log_every_episodes=1, window_episodes=10, checkpoint_every_steps=200),
        validation=ValidationConfig(every_steps=300, episodes=3),
    )


def baseline_fast() -> RunConfig:
    """The standard-DRL baseline on the ``fast`` preset's budget: its steps and network widths
    (the paper's plain networks, without ``fast``'s goal-frame input features)."""
    base, budget = baseline(), fast()
    return replace(
        base,
        # The budget, not fast's tuning: the baseline keeps SAC's constant step size.
        algo=replace(base.algo, total_timesteps=budget.algo.total_timesteps),
        networks=replace(budget.networks, goal_frame_features=False),
    )


PRESETS = {"fast": fast, "paper": paper, "baseline": baseline, "baseline-fast": baseline_fast, "smoke": smoke}


def preset(name: str) -> RunConfig:
    """The preset called ``name``; a clear error lists the known ones."""
    try:
        return PRESETS[name]()
    except KeyError:
        raise ValueError(f"unknown preset {name!r}; choose one of: {', '.join(PRESETS)}") from None
