"""The planner through the same evaluation as learned policies, and the feasible-path SPL."""

import json
import math

import pytest

from dasmr.cli import main
from dasmr.envs import EnvConfig
from dasmr.planning import reference
from dasmr.planning.reference import feasible_lengths


def test_plan_command(tmp_path, capsys):
    out = tmp_path / "plan.png"
    assert main(["plan", "--goal", "1.5", "1.0", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "success: True" in printed and out.stat().st_size > 10_000


def test_plan_command_rejects_bad_goal(capsys):
    assert main(["plan", "--goal", "0", "1.0"]) == 2
    assert "obstacle" in capsys.readouterr().err


def test_evaluate_planner_with_feasible_spl(tmp_path, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path))  # the cache goes under ~/.cache
    args = [
        "evaluate",
        "--planner",
        "--feasible-spl",
        "--goals",
        "seen",
        "--episodes",
        "3",
        "--out",
        str(tmp_path / "eval"),
    ]
    assert main(args) == 0
    metrics = json.loads((tmp_path / "eval" / "reeds-shepp-planner" / "seen" / "metrics.json").read_text())
    assert metrics["episodes"] == 3
    assert 0.0 < metrics["spl_feasible"] <= 1.0 and metrics["success_rate"] > 0
    assert "SPL feasible" in (tmp_path / "eval" / "table.md").read_text()


def test_feasible_lengths_are_cached(tmp_path, monkeypatch):
    cache = tmp_path / "lengths.json"
    goals = [(1.5, 1.0), (-1.0, 1.5)]
    first = feasible_lengths(EnvConfig(), goals, cache)
    assert all(length >= math.hypot(*g) - 0.15 for length, g in zip(first, goals, strict=True))

    def no_planning(*args, **kwargs):
        raise AssertionError("planned again despite the cache")

    monkeypatch.setattr(reference, "plan", no_planning)
    assert feasible_lengths(EnvConfig(), goals, cache) == first
    with pytest.raises(AssertionError):
        feasible_lengths(EnvConfig(distance_threshold_m=0.2), goals, cache)  # another task: replans
