import json
import re
from dataclasses import replace

import pytest

from dasmr.configio import from_dict, to_dict
from dasmr.training.config import RunConfig, apply_overrides
from dasmr.training.presets import PRESETS, preset


def test_paper_preset_is_table_one():
    c = preset("paper")
    assert c.networks.actor_units == (256, 256)
    assert c.networks.critic_units == (1024, 1024)
    assert c.algo.learning_rate == 3e-4
    assert c.algo.buffer_size == 1_000_000
    assert c.algo.batch_size == 256
    assert c.algo.gamma == 0.99
    assert c.her.enabled and c.her.goal_selection_strategy == "future"
    assert c.her.n_sampled_goal == 16
    assert c.env.distance_threshold_m == 0.15
    assert c.algo.seed == 9527
    assert c.algo.total_timesteps == 300_000
    assert c.algo.algorithm == "crossq"
    assert c.algo.learning_starts > c.env.max_episode_steps == 800


def test_baseline_is_plain_sac_dense_no_her_same_budget():
    b, p = preset("baseline"), preset("paper")
    assert b.algo.algorithm == "sac" and not b.her.enabled and b.env.reward_type == "dense"
    assert b.networks == p.networks and b.algo.total_timesteps == p.algo.total_timesteps


def test_fast_keeps_the_papers_task_reward_and_method():
    f, p = preset("fast"), preset("paper")
    assert f.env == p.env  # same robot, scene, goals, reward, state, action, episode limit
    assert f.algo.algorithm == "crossq" and f.her.enabled and f.her.n_sampled_goal == 16
    assert f.algo.gradient_steps / f.algo.train_freq == 0.5  # half an update per env step
    assert f.algo.policy_delay == 1  # ... and an actor update at each of them
    assert f.algo.batch_size == p.algo.batch_size // 2 == 128  # ... on half the paper's batch
    assert f.validation.every_steps == 50_000  # the best validated actor is kept ...
    assert f.validation.start_fraction == 0.5  # ... validated in the run's second half
    assert f.validation.average_decay == 0.9998  # ... or its moving average, if that validates better
    assert f.validation.average_start_fraction == 0.5  # ... in the run's second half
    assert p.validation.average_decay is None  # the paper's preset validates its actor alone
    assert (f.algo.learning_rate, f.algo.learning_rate_final) == (3e-4, 3e-5)  # annealed ...
    assert f.algo.learning_rate_anneal_start_fraction == 0.8  # ... over the last 100k steps
    assert f.algo.greedy_episode_share == 0.3  # greedy training episodes ...
    assert f.algo.greedy_episode_start_fraction == 0.5  # ... in the run's second half
    assert p.algo.greedy_episode_share == 0.0  # the paper's preset samples every action
    assert f.algo.exploration_noise_exponent == 1.0  # pink exploration noise ...
    assert f.algo.exploration_noise_end_fraction == 0.5  # ... in the run's first half, then white
    assert p.algo.exploration_noise_exponent == 0.0  # ... where the paper's is white
    assert f.training_goals.near_obstacle_share == 0.1  # a tenth of the goals beside the obstacle ...
    assert f.training_goals.near_obstacle_start_fraction == 0.5  # ... in the run's second half
    assert p.training_goals.near_obstacle_share == 0.0  # ... where the paper's are uniform
    assert f.algo.critic_target_pessimism_late == 0.5  # critics bootstrap from min and mean ...
    assert f.algo.critic_target_pessimism_late_start_fraction == 0.5  # ... in the run's second half
    assert p.algo.critic_target_pessimism == 1.0 and p.algo.critic_target_pessimism_late is None  # min
    assert f.networks.actor_units == p.networks.actor_units
    assert f.networks.goal_frame_features  # goal-frame input features ...
    assert not p.networks.goal_frame_features  # ... where the paper's networks read the state alone


def test_baseline_fast_is_the_baseline_on_the_fast_budget():
    bf, b, f = preset("baseline-fast"), preset("baseline"), preset("fast")
    assert bf.env == b.env and bf.her == b.her and bf.algo.algorithm == "sac"
    assert (
        bf.networks.critic_units == f.networks.critic_units
        and bf.algo.total_timesteps == f.algo.total_timesteps
    )
    assert bf.networks.goal_frame_features == b.networks.goal_frame_features  # the baseline's plain networks
    assert bf.algo.learning_rate_final is None  # SAC's constant step size, as the baseline's
    assert bf.algo.greedy_episode_share == 0.0  # and SAC's sampled actions throughout
    assert bf.algo.exploration_noise_exponent == 0.0  # with SAC's white noise
    assert bf.validation == b.validation  # and its validation: the actor alone


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_config_round_trips_through_json(name):
    c = preset(name)
    assert from_dict(RunConfig, json.loads(json.dumps(to_dict(c)))) == c


def test_overrides_are_typed():
    c = apply_overrides(
        preset("paper"),
        [
            "algo.total_timesteps=5000",
            "networks.critic_units=[512, 512]",
            "env.terminate_on_success=false",
            "algo.algorithm=sac",
            "env.robot.wheel_radius_m=0.2",
        ],
    )
    assert c.algo.total_timesteps == 5000 and c.networks.critic_units == (512, 512)
    assert c.env.terminate_on_success is False and c.algo.algorithm == "sac"
    assert c.env.robot.wheel_radius_m == 0.2
    assert c.algo.learning_rate_final is None
    assert apply_overrides(c, ["algo.learning_rate_final=3e-5"]).algo.learning_rate_final == 3e-5
    assert apply_overrides(c, ["algo.learning_rate_final=1"]).algo.learning_rate_final == 1.0
    assert (
        apply_overrides(
            c, ["algo.learning_rate_final=3e-5", "algo.learning_rate_final=null"]
        ).algo.learning_rate_final
        is None
    )


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("algo.nope=1", "algo.nope"),
        ("nope.x=1", "nope.x"),
        ("algo.batch_size=abc", "batch_size must be an integer"),
        ("algo.batch_size=2000000", "exceeds algo.buffer_size"),
        ("algo.learning_starts=100", "must exceed one episode"),
        ("algo.gamma=1.5", "gamma"),
        ("networks.critic_units=[]", "critic_units"),
        ("algo.algorithm=ppo", "algorithm"),
        ("env.reward_type=shaped", "reward_type"),
        ("env.distance_threshold_m=-1", "distance_threshold_m"),
        ("her.copy_info_dict=1", "true or false"),
        ("algo.batch_size", "section.field=value"),
        ("algo.exploration_hold_steps=0", "exploration_hold_steps must be a positive integer"),
        ("algo.exploration_hold_steps=3", "must divide algo.train_freq"),
        ('algo.target_entropy="low"', "target_entropy must be 'auto' or a number"),
        ("algo.learning_rate_final=0", "learning_rate_final must be positive"),
        ("algo.learning_rate_final=fast", "learning_rate_final must be a number"),
        ("algo.learning_rate_anneal_start_fraction=0.5", "needs algo.learning_rate_final"),
        ("algo.learning_rate_anneal_start_fraction=-1", "anneal_start_fraction must lie in"),
        ("algo.learning_rate_anneal_start_fraction=1", "anneal_start_fraction must lie in"),
        ("algo.exploration_noise_exponent=-1", "exploration_noise_exponent must be >= 0"),
        ("algo.exploration_noise_exponent=true", "exploration_noise_exponent must be a number"),
        ('algo.exploration_noise_exponent="pink"', "exploration_noise_exponent must be a number"),
        ("algo.exploration_noise_end_fraction=1.5", re.escape("end_fraction must lie in [0, 1]")),
        ("algo.exploration_noise_end_fraction=0.5", "exponent is 0 \\(white\\)"),
        ('algo.target_entropy_late="low"', "target_entropy_late must be a number"),
        ("algo.target_entropy_late=true", "target_entropy_late must be a number"),
        ("algo.gamma_late=1.5", re.escape("gamma_late must be a discount factor in (0, 1]")),
        ("algo.gamma_late=0", re.escape("gamma_late must be a discount factor in (0, 1]")),
        ("algo.gamma_late=true", "gamma_late must be a number"),
        ("algo.gamma_late_start_fraction=1", "gamma_late_start_fraction must lie in"),
        ("algo.critic_target_pessimism=1.5", re.escape("critic_target_pessimism must lie in [0, 1]")),
        ("algo.critic_target_pessimism=-0.5", "1: SBX's minimum, 0: their mean"),
        ("algo.critic_target_pessimism_late=true", "critic_target_pessimism_late must be a number"),
        ("algo.critic_target_pessimism_late=2", re.escape("critic_target_pessimism_late must lie in [0, 1]")),
        ("algo.critic_target_pessimism_late_start_fraction=1", "pessimism_late_start_fraction must lie in"),
        ("her.n_sampled_goal_late=0", "n_sampled_goal_late must be a positive integer or null"),
        ("her.n_sampled_goal_late=2.5", "n_sampled_goal_late must be an integer"),
        ("her.n_sampled_goal_late=true", "n_sampled_goal_late must be an integer"),
        ("her.n_sampled_goal_late_start_fraction=1", "n_sampled_goal_late_start_fraction must lie in"),
        ("networks.obstacle_distance_features=true", "set networks.goal_frame_features=true as well"),
        ("training_goals.near_obstacle_share=1.5", re.escape("near_obstacle_share must lie in [0, 1]")),
        ("training_goals.near_obstacle_start_fraction=1", "near_obstacle_start_fraction must lie in"),
        ("training_goals.near_obstacle_radius_m=0.4", "must exceed the env's goal exclusion radius"),
        ("algo.resume_draw=-1", "resume_draw must be an integer >= 0"),
        ("algo.resume_draw=true", "resume_draw must be an integer"),
    ],
)
def test_bad_overrides_name_the_field(override, message):
    with pytest.raises(ValueError, match=message):
        apply_overrides(preset("paper"), [override])


@pytest.mark.parametrize(
    "setting", ["algo.critic_target_pessimism=0.5", "algo.critic_target_pessimism_late=0"]
)
def test_the_critic_target_pessimism_is_crossq_only(setting):
    """Plain SAC (the baseline) bootstraps from its target networks: a pessimism is refused
    there, with the way out named, and accepted for CrossQ."""
    with pytest.raises(ValueError, match=re.escape("leave them at 1 and null, or set algo.algorithm=crossq")):
        apply_overrides(preset("baseline"), [setting])
    assert apply_overrides(preset("fast"), [setting]).algo.algorithm == "crossq"


@pytest.mark.parametrize("other", ["algo.exploration_hold_steps=16", "algo.numpy_exploration=false"])
def test_coloured_noise_needs_the_numpy_sampler(other):
    fast = preset("fast")
    with pytest.raises(ValueError, match="exploration_noise_exponent colours the numpy sampler") as refused:
        apply_overrides(fast, [other])  # fast's pink noise with either of them
    assert "set algo.exploration_noise_exponent=0 and algo.exploration_noise_end_fraction=1 too" in str(
        refused.value
    )  # says what to do
    white = apply_overrides(
        fast, ["algo.exploration_noise_exponent=0", "algo.exploration_noise_end_fraction=1", other]
    )
    assert white.algo.exploration_noise_exponent == 0


def test_obstacle_distances_extend_the_goal_frame_features():
    fast = preset("fast")
    assert not fast.networks.obstacle_distance_features  # off in the preset
    on = apply_overrides(fast, ["networks.obstacle_distance_features=true"])  # fast has goal-frame features
    assert on.networks.obstacle_distance_features and on.networks.goal_frame_features


def test_goals_beside_the_obstacle_are_fasts_alone_and_need_a_band_inside_the_goal_region():
    for name in set(PRESETS) - {"fast"}:
        assert preset(name).training_goals.near_obstacle_share == 0.0  # the paper's uniform goals
    on = apply_overrides(preset("paper"), ["training_goals.near_obstacle_share=1"])  # the band alone
    assert on.training_goals.near_obstacle_share == 1.0
    # A scene whose goal region lies far from the obstacle has no goal beside it: refused up front,
    # also for fast, which draws a tenth of its goals there unless told otherwise.
    far = ["env.goal_y_range_m=[1.8, 2.0]", "training_goals.near_obstacle_share=0.2"]
    for name, overrides in (("paper", far), ("fast", far[:1])):
        with pytest.raises(ValueError, match=r"choose a larger radius .*near_obstacle_share=0 for uniform"):
            apply_overrides(preset(name), overrides)
    off = apply_overrides(preset("paper"), far[:1])  # no goals beside the obstacle: nothing to check
    assert off.training_goals.near_obstacle_share == 0.0


def test_coloured_noise_may_end_part_way():
    """fast's pink noise gives way to white half way; 1 never does, 0 from the start."""
    assert preset("fast").algo.exploration_noise_end_fraction == 0.5
    throughout = apply_overrides(preset("fast"), ["algo.exploration_noise_end_fraction=1"])
    assert (
        throughout.algo.exploration_noise_end_fraction == 1
        and throughout.algo.exploration_noise_exponent == 1.0
    )
    at_once = apply_overrides(preset("fast"), ["algo.exploration_noise_end_fraction=0"])
    assert at_once.algo.exploration_noise_end_fraction == 0


def test_a_late_entropy_target_needs_a_learned_coefficient():
    late = apply_overrides(preset("fast"), ["algo.target_entropy_late=-4"])
    assert late.algo.target_entropy_late == -4 and late.algo.target_entropy_late_start_fraction == 0.5
    with pytest.raises(ValueError, match=re.escape("algo.ent_coef is fixed (0.05): set algo.ent_coef=auto")):
        apply_overrides(preset("fast"), ['algo.ent_coef="0.05"', "algo.target_entropy_late=-4"])


@pytest.mark.parametrize("value", [True, "0.5", float("nan"), 1.5, -0.25])
def test_the_end_of_coloured_noise_is_a_share_up_to_one(value):
    config = apply_overrides(preset("fast"), [])
    with pytest.raises(ValueError, match=re.escape("exploration_noise_end_fraction must lie in [0, 1]")):
        replace(config, algo=replace(config.algo, exploration_noise_end_fraction=value))


def test_a_late_number_of_relabelled_goals_needs_her():
    message = "her.n_sampled_goal_late changes HER's sampling, which is off"
    with pytest.raises(ValueError, match=re.escape(message)):
        apply_overrides(preset("baseline"), ["her.n_sampled_goal_late=8"])


@pytest.mark.parametrize("value", [True, 2.5, 0])
def test_a_late_number_of_relabelled_goals_built_in_python_is_checked(value):
    config = preset("fast")
    message = "her.n_sampled_goal_late must be a positive integer or null"
    with pytest.raises(ValueError, match=re.escape(message)):
        replace(config, her=replace(config.her, n_sampled_goal_late=value))


SHARES = [
    "algo.learning_rate_anneal_start_fraction",
    "validation.average_start_fraction",
    "validation.start_fraction",
    "algo.greedy_episode_share",
    "algo.greedy_episode_start_fraction",
    "algo.target_entropy_late_start_fraction",
    "algo.gamma_late_start_fraction",
    "algo.critic_target_pessimism_late_start_fraction",
    "her.n_sampled_goal_late_start_fraction",
]


@pytest.mark.parametrize("field", SHARES)
@pytest.mark.parametrize("value", [True, "0.5", float("nan"), 1.0, -0.25])
def test_a_share_built_in_python_is_checked_alike(field, value):
    """The shares (of the run, of its episodes) go through one check, which a config built in
    Python (no override parsing; a RunConfig checks itself when built) meets too: booleans,
    text, NaN and values outside [0, 1) are refused."""
    section, name = field.split(".")
    config = apply_overrides(preset("fast"), [])
    with pytest.raises(ValueError, match=re.escape(f"{field} must lie in [0, 1)")):
        replace(config, **{section: replace(getattr(config, section), **{name: value})})


def test_unknown_preset():
    with pytest.raises(ValueError, match="fast, paper, baseline, baseline-fast, smoke"):
        preset("fastest")


def test_relabelled_success_terminal_needs_terminating_episodes():
    with pytest.raises(ValueError, match=r"env\.terminate_on_success"):
        apply_overrides(
            preset("paper"), ["her.relabelled_success_terminates=true", "env.terminate_on_success=false"]
        )
    config = apply_overrides(preset("paper"), ["her.relabelled_success_terminates=true"])
    assert config.her.relabelled_success_terminates


def test_a_resume_draw_reseeds_the_resume_and_draw_0_keeps_the_old_seed():
    algo = preset("fast").algo
    draws = [replace(algo, resume_draw=d).resume_seed(250_000) for d in range(4)]
    assert draws[0] == algo.seed + 250_000  # runs from before draws existed resume as they did
    assert len(set(draws)) == 4 and all(0 <= seed < 2**32 for seed in draws)  # numpy's seed range
    assert replace(algo, resume_draw=1).resume_seed(275_008) != draws[1]  # each resume its own
