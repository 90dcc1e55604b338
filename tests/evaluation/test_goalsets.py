import numpy as np
import pytest

from dasmr.envs import EnvConfig
from dasmr.evaluation.goalsets import grid_goals, load_goal_file, seen_goals, unseen_goals

C = EnvConfig()


def test_seen_and_unseen_are_deterministic_and_differ():
    assert seen_goals(C, 9527, 10) == seen_goals(C, 9527, 10)
    assert unseen_goals(C, 10) == unseen_goals(C, 10)
    assert seen_goals(C, 9527, 10) != unseen_goals(C, 10)
    assert unseen_goals(C, 5, seed=7) == unseen_goals(C, 5, seed=7) != unseen_goals(C, 5, seed=8)
    assert seen_goals(C, 9527, 20)[:10] == seen_goals(C, 9527, 10)


def test_grid_covers_region_and_margin_but_skips_the_obstacle():
    goals, xs, ys = grid_goals(C, 0.25, margin_m=0.5)
    g = np.array(goals)
    assert g[:, 0].min() == pytest.approx(-2.5) and g[:, 1].max() == pytest.approx(2.5)
    assert np.hypot(g[:, 0], g[:, 1] - 0.8).min() >= C.goal_exclusion_radius_m
    assert len(goals) < len(xs) * len(ys)


def test_goal_files(tmp_path):
    csv_file = tmp_path / "goals.csv"
    csv_file.write_text("x,y\n1.0, 1.5\n-1.0,2.0\n")
    assert load_goal_file(csv_file, C) == [(1.0, 1.5), (-1.0, 2.0)]
    json_file = tmp_path / "goals.json"
    json_file.write_text("[[0.5, 2.0]]")
    assert load_goal_file(json_file, C) == [(0.5, 2.0)]


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("", "empty"),
        ("x,y\n", "no goals"),
        ("1.0\n", "two numbers"),
        ("a,b\n1,x\n", "two numbers"),
        ("9.0, 1.0\n", "outside the workspace"),
        ("0.0, 1.0\n", "obstacle"),
    ],
)
def test_bad_goal_files_are_explained(tmp_path, content, message):
    path = tmp_path / "g.csv"
    path.write_text(content)
    with pytest.raises(ValueError, match=message):
        load_goal_file(path, C)


def test_missing_goal_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_goal_file(tmp_path / "none.csv", C)
