"""Metric definitions on hand-made episodes."""

import math

import numpy as np
import pytest

from dasmr.evaluation.episode import EpisodeRecord
from dasmr.evaluation.metrics import (
    direction_reversals,
    final_goal_side,
    near_miss,
    no_progress,
    path_length,
    spl,
    stalled,
    stopped_short,
    succeeded,
    success_step,
    summarize,
    wilson_interval,
)


def episode(
    xs, ys, goal=(1.0, 0.0), collision_at=None, oob_at=None, speed=None, clearance=None, action=None, yaw=None
):
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    n = len(xs) - 1
    distance = np.hypot(xs - goal[0], ys - goal[1])
    collision = np.zeros(n, bool)
    oob = np.zeros(n, bool)
    if collision_at is not None:
        collision[collision_at - 1] = True
    if oob_at is not None:
        oob[oob_at - 1] = True
    return EpisodeRecord(
        goal=np.array(goal),
        distance_threshold_m=0.15,
        dt_s=0.025,
        max_steps=800,
        x=xs,
        y=ys,
        yaw=np.zeros(n + 1) if yaw is None else np.asarray(yaw, float),
        speed=np.ones(n + 1) if speed is None else np.asarray(speed, float),
        steering=np.zeros((n + 1, 4)),
        clearance=np.full(n + 1, 0.3) if clearance is None else np.asarray(clearance, float),
        distance=distance,
        action=np.zeros((n, 2)) if action is None else np.asarray(action, float),
        command_v=np.zeros(n),
        command_omega=np.zeros(n),
        reward=np.zeros(n),
        collision=collision,
        out_of_bounds=oob,
    )


STRAIGHT = episode([0.0, 0.3, 0.6, 0.9], [0, 0, 0, 0])  # reaches 0.1 m from the goal at step 3


def test_straight_success():
    assert success_step(STRAIGHT) == 3 and succeeded(STRAIGHT)
    assert path_length(STRAIGHT) == pytest.approx(0.9)
    # l = 1.0, p = 0.9: capped at 1 by max(p, l)
    assert spl([STRAIGHT]) == pytest.approx(1.0)


def test_detour_lowers_spl():
    detour = episode([0.0, 0.0, 1.0, 1.0], [0.0, 1.0, 1.0, 0.05])
    assert succeeded(detour)
    assert spl([detour]) == pytest.approx(1.0 / 2.95)
    assert spl([detour, STRAIGHT]) == pytest.approx((1.0 / 2.95 + 1.0) / 2)
    assert spl([detour], reference_lengths=[2.0]) == pytest.approx(2.0 / 2.95)


def test_collision_before_reaching_is_failure_even_if_reached_later():
    e = episode([0.0, 0.3, 0.6, 0.9], [0, 0, 0, 0], collision_at=1)
    assert not succeeded(e) and spl([e]) == 0.0


def test_collision_after_success_does_not_undo_it():
    e = episode([0.0, 0.9, 0.9], [0, 0, 0], collision_at=2)
    assert success_step(e) == 1


def test_leaving_workspace_is_failure():
    e = episode([0.0, 0.5, 0.9], [0, 0, 0], oob_at=1)
    assert not succeeded(e)


def test_never_reached():
    e = episode([0.0, 0.2, 0.4], [0, 0, 0])
    assert success_step(e) is None


def test_wilson_interval_known_values():
    low, high = wilson_interval(97, 100)
    assert low == pytest.approx(0.9155, abs=1e-3) and high == pytest.approx(0.9897, abs=1e-3)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == pytest.approx(1.0)


def test_direction_reversals_ignore_standstill():
    e = episode([0, 0, 0, 0, 0, 0, 0], [0] * 7, speed=[0.0, 0.3, 0.01, -0.2, -0.3, 0.0, 0.4])
    assert direction_reversals(e) == 2


def dithering(n_steps, window, flip_everywhere=True):
    """A failed episode standing still whose speed action alternates over the last ``window``."""
    v = np.full(n_steps, 0.3)
    signs = np.where(np.arange(window) % 2 == 0, 0.02, -0.02)
    if not flip_everywhere:
        signs[window // 2] = signs[window // 2 - 1]  # one step without a sign change
    v[-window:] = signs
    return episode([0.0] * (n_steps + 1), [0.0] * (n_steps + 1), action=np.column_stack([v, v]))


def test_stall_is_a_failure_flipping_speed_sign_every_step_of_the_window():
    assert stalled(dithering(300, 200), window_steps=200)
    assert not stalled(dithering(300, 200, flip_everywhere=False), window_steps=200)
    assert not stalled(dithering(300, 100), window_steps=200)  # dithered only the last 100 steps
    assert not stalled(dithering(150, 150), window_steps=200)  # shorter than the window
    assert not stalled(STRAIGHT, window_steps=2)  # a success never stalls
    with pytest.raises(ValueError, match="at least 2"):
        stalled(STRAIGHT, window_steps=1)
    assert summarize([dithering(300, 200), STRAIGHT])["stall_rate"] == 50.0


def test_stopped_short_is_a_failure_whose_centre_ends_standing():
    standing = dithering(300, 200)  # x = y = 0 throughout
    assert stopped_short(standing, window_steps=200)
    creeping = episode(np.linspace(0.0, 0.1, 301), [0.0] * 301)  # 0.1 m in 300 steps, never near the goal
    assert stopped_short(creeping, window_steps=100)  # 0.033 m over the last 100 steps
    assert not stopped_short(creeping, window_steps=200)  # 0.067 m over the last 200 steps
    assert not stopped_short(dithering(150, 150), window_steps=200)  # shorter than the window
    assert not stopped_short(STRAIGHT, window_steps=1)  # a success never stops short
    with pytest.raises(ValueError, match="at least 1"):
        stopped_short(STRAIGHT, window_steps=0)
    assert summarize([standing, creeping, STRAIGHT])["stop_rate"] == pytest.approx(100.0 / 3)


def test_near_miss_is_a_clean_failure_ending_close_to_the_goal():
    close = episode([0.0, 0.3, 0.6], [0, 0, 0])  # ends 0.4 m short
    assert near_miss(close) and not near_miss(close, within_m=0.3)
    assert not near_miss(STRAIGHT)  # a success
    assert not near_miss(episode([0.0, 0.2], [0, 0]))  # ends 0.8 m away
    assert not near_miss(episode([0.0, 0.3, 0.6], [0, 0, 0], collision_at=1))
    assert not near_miss(episode([0.0, 0.3, 0.6], [0, 0, 0], oob_at=2))


def test_no_progress_is_a_clean_failure_never_closer_to_the_goal_than_its_start():
    rocking = episode([0.0, 0.05, 0.0, 0.05, 0.0], [0] * 5)  # 1 m from the goal, never 0.1 m closer
    assert no_progress(rocking) and not no_progress(rocking, margin_m=0.04)
    away = episode([0.0, -0.5, -1.0], [0, 0, 0])
    assert no_progress(away)
    assert not no_progress(episode([0.0, 0.3, 0.2], [0, 0, 0]))  # came 0.3 m closer, then failed
    assert not no_progress(STRAIGHT)  # a success
    assert not no_progress(episode([0.0, 0.05, 0.0], [0, 0, 0], collision_at=1))
    assert not no_progress(episode([0.0, -0.5, -1.0], [0, 0, 0], oob_at=2))
    assert summarize([rocking, away, STRAIGHT, episode([0.0, 0.3], [0, 0])])["no_progress_rate"] == 50.0


@pytest.mark.parametrize(
    ("yaw", "side"),
    [
        (0.0, "ahead"),
        (0.7, "ahead"),
        (0.8, "beside"),
        (-math.pi / 2, "beside"),
        (2.4, "behind"),
        (math.pi, "behind"),
        (-3.0, "behind"),
        (2 * math.pi + 0.1, "ahead"),
    ],
)
def test_final_goal_side_is_the_goal_bearing_in_the_robot_frame(yaw, side):
    # goal straight along +x from the final position: the bearing in the robot frame is -yaw
    assert final_goal_side(episode([0.0, 0.6], [0, 0], yaw=[0.0, yaw])) == side


def test_summary_counts_near_misses_by_goal_side():
    behind = episode([0.0, 0.6], [0, 0], yaw=[0.0, math.pi])
    beside = episode([0.0, 0.6], [0, 0], yaw=[0.0, 1.5])
    m = summarize([STRAIGHT, behind, beside, behind, episode([0.0, 0.2], [0, 0])])
    assert m["near_miss_rate"] == pytest.approx(60.0)
    assert m["near_miss_goal_side"] == {"ahead": 0, "beside": 1, "behind": 2}


def test_summary_keys_and_values():
    far = episode([0.0, 0.2], [0.0, 0.0])  # final distance 0.8
    m = summarize([STRAIGHT, far])
    assert m["success_rate"] == 50.0
    assert m["ae_mean"] == pytest.approx((0.1 + 0.8) / 2)
    assert m["ae_std"] == pytest.approx(0.35)
    assert m["spl"] == pytest.approx(0.5)
    assert m["collision_rate"] == 0.0 and m["episodes"] == 2
    assert m["time_to_goal_s"] == pytest.approx(3 * 0.025)
    low, high = m["success_rate_ci95"]
    assert low < 50 < high
    assert m["goals"] == [[1.0, 0.0], [1.0, 0.0]]
    assert "spl_feasible" not in m
    assert summarize([STRAIGHT], reference_lengths=[0.5])["spl_feasible"] == pytest.approx(0.5 / 0.9)
    with pytest.raises(ValueError):
        summarize([])
    assert math.isnan(summarize([far])["time_to_goal_s"])


def test_record_round_trips(tmp_path):
    STRAIGHT.save(tmp_path / "e.npz")
    again = EpisodeRecord.load(tmp_path / "e.npz")
    assert np.array_equal(again.x, STRAIGHT.x) and again.dt_s == 0.025 and again.max_steps == 800
