"""Which runs the training-curve plot draws as one configuration (mean and band over seeds)."""

from dasmr.configio import write_json
from dasmr.plotting.curves import _group_key
from dasmr.training.config import apply_overrides
from dasmr.training.presets import fast


def test_runs_differing_only_in_seed_length_or_logging_are_one_curve(tmp_path):
    variants = {
        "a": [],
        "b": ["algo.seed=1", "algo.total_timesteps=300000", "log.checkpoint_every_steps=10000"],
        "c": ["algo.gamma=0.99"],
    }
    for name, overrides in variants.items():
        (tmp_path / name).mkdir()
        write_json(tmp_path / name / "config.json", apply_overrides(fast(), overrides))
    assert _group_key(tmp_path / "a") == _group_key(tmp_path / "b") != _group_key(tmp_path / "c")
