"""Loading trained models for inference: no environment, no replay buffer, any JAX device."""

from __future__ import annotations

from pathlib import Path

from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from dasmr.training.algorithms import ALGORITHMS
from dasmr.training.config import Algorithm
from dasmr.training.rundir import FINAL_MODEL, load_run_config

NO_BUFFER = {"replay_buffer_class": None, "replay_buffer_kwargs": {}, "buffer_size": 1}
"""``custom_objects`` for loading a model without its replay buffer: saved HER models would
otherwise rebuild theirs (1e6 transitions) on load, and refuse to load without an env to relabel
with; inference needs neither."""


def load_model(path: Path, algorithm: Algorithm) -> OffPolicyAlgorithm:
    """Load an SBX model zip for inference."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no model file at {path}")
    return ALGORITHMS[algorithm].load(path, custom_objects=NO_BUFFER, device="cpu")


def load_run_model(run_dir: Path, best: bool = False) -> OffPolicyAlgorithm:
    """The final model of a run directory, or its newest checkpoint's when it is unfinished;
    ``best``: the model that did best in validation during training (``best_model.zip``)."""
    from dasmr.training.checkpoint import latest_checkpoint
    from dasmr.training.validation_log import BEST_MODEL

    run_dir = Path(run_dir)
    config = load_run_config(run_dir)
    if best:
        path = run_dir / BEST_MODEL
        if not path.is_file():
            raise FileNotFoundError(
                f"run {run_dir} has no {BEST_MODEL}: it was trained with validation off "
                "(validation.every_steps=0) or has not validated yet; leave out --best to use "
                "its final model"
            )
        return load_model(path, config.algo.algorithm)
    path = run_dir / FINAL_MODEL
    if not path.is_file():
        checkpoint = latest_checkpoint(run_dir)
        if checkpoint is None:
            raise FileNotFoundError(
                f"run {run_dir} has neither a final {FINAL_MODEL} nor a complete checkpoint"
            )
        path = checkpoint.model_path
    return load_model(path, config.algo.algorithm)
