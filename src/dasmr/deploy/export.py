"""Export an SBX CrossQ/SAC model's deterministic actor to a :class:`NumpyPolicy` (or ONNX).

CrossQ's actor normalises its input and every hidden layer with BatchRenorm. In inference mode a
BatchRenorm layer is the affine map x * a + c with a = scale / sqrt(var + eps) and
c = bias - mean * a (running statistics), so each one folds exactly into the dense layer that
follows it. The result is a plain ReLU MLP with a tanh head: the mean action, i.e. what
``model.predict(obs, deterministic=True)`` returns.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from dasmr.deploy.numpy_policy import NumpyPolicy

BATCH_RENORM_EPSILON = 0.001
"""sbx.common.jax_layers.BatchRenorm's default epsilon, used by CrossQ's actor."""


def _fold(
    affine: tuple[np.ndarray, np.ndarray], kernel: np.ndarray, bias: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Dense(x * a + c) as one dense layer: W' = diag(a) W, b' = c W + b."""
    a, c = affine
    return (a[:, None] * kernel).astype(np.float32), (c @ kernel + bias).astype(np.float32)


def _norm_affine(params: dict[str, Any], stats: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    scale = np.asarray(params["scale"], np.float64)
    a = scale / np.sqrt(np.asarray(stats["var"], np.float64) + BATCH_RENORM_EPSILON)
    c = np.asarray(params["bias"], np.float64) - np.asarray(stats["mean"], np.float64) * a
    return a, c


@dataclass(frozen=True)
class FoldedActor:
    """An SBX actor in inference mode as plain layers: ReLU hidden layers, then the two heads of
    its squashed Gaussian, each a (weight, bias) pair with any BatchRenorm folded in."""

    hidden: tuple[tuple[np.ndarray, np.ndarray], ...]
    mean_head: tuple[np.ndarray, np.ndarray]
    log_std_head: tuple[np.ndarray, np.ndarray]


def fold_actor(model: OffPolicyAlgorithm) -> FoldedActor:
    """The actor of an SBX CrossQ or SAC model with its batch normalisation folded away."""
    state = model.policy.actor_state
    # SAC's actor state holds its variables under the "params" collection, CrossQ's directly.
    tree = state.params.get("params", state.params)
    params = {k: {n: np.asarray(v, np.float64) for n, v in layer.items()} for k, layer in tree.items()}
    stats = getattr(state, "batch_stats", None) or {}
    dense = sorted((k for k in params if k.startswith("Dense_")), key=lambda k: int(k.split("_")[1]))
    norms = sorted((k for k in params if k.startswith("BatchRenorm_")), key=lambda k: int(k.split("_")[1]))
    use_norm = bool(norms) and getattr(model.policy.actor, "use_batch_norm", False)
    n_hidden = len(dense) - 2  # the last two layers are the heads: mean, log_std

    def layer(name: str, norm_index: int) -> tuple[np.ndarray, np.ndarray]:
        kernel, bias = params[name]["kernel"], params[name]["bias"]
        if use_norm:
            norm = norms[norm_index]
            kernel, bias = _fold(_norm_affine(params[norm], stats[norm]), kernel, bias)
        return np.asarray(kernel, np.float32), np.asarray(bias, np.float32)

    # BatchRenorm i normalises the input of hidden layer i; the last one feeds both heads.
    return FoldedActor(
        hidden=tuple(layer(name, i) for i, name in enumerate(dense[:n_hidden])),
        mean_head=layer(dense[n_hidden], n_hidden),
        log_std_head=layer(dense[n_hidden + 1], n_hidden),
    )


def export_policy(
    model: OffPolicyAlgorithm, metadata: dict[str, object], actor: FoldedActor | None = None
) -> NumpyPolicy:
    """The deterministic actor of an SBX CrossQ or SAC model as a numpy MLP (from ``actor``, the
    model's already folded actor, when given)."""
    actor = actor if actor is not None else fold_actor(model)
    layers = [*actor.hidden, actor.mean_head]
    space = model.observation_space
    keys = tuple(space.spaces.keys())
    return NumpyPolicy(
        weights=tuple(w for w, _ in layers),
        biases=tuple(b for _, b in layers),
        observation_keys=keys,
        observation_sizes=tuple(int(np.prod(space[k].shape)) for k in keys),
        action_low=np.asarray(model.action_space.low, np.float32),
        action_high=np.asarray(model.action_space.high, np.float32),
        metadata=metadata,
        input_features=getattr(model.policy.actor, "input_features", None),
    )


def export_run(run_dir: Path, fmt: str, out: Path | None = None, best: bool = False) -> Path:
    """Export a run's model (final, else newest checkpoint; ``best``: its best validated one) as
    ``policy.npz`` or ``policy.onnx`` (``policy-best.*`` for the best one by default).

    The export carries the run's env config and network sizes as metadata, so it documents the
    robot and task it was trained for. An existing output file is not overwritten.
    """
    from dasmr.training.loading import load_run_model
    from dasmr.training.rundir import export_metadata, load_run_config

    if fmt not in ("npz", "onnx"):
        raise ValueError(f"--format must be npz or onnx, got {fmt!r}")
    run_dir = Path(run_dir)
    out = Path(out) if out is not None else run_dir / f"policy{'-best' if best else ''}.{fmt}"
    if out.exists():
        raise FileExistsError(f"{out} already exists: choose another --out or remove it")
    config = load_run_config(run_dir)
    model = load_run_model(run_dir, best)
    policy = export_policy(model, {**export_metadata(config, run_dir), "steps": int(model.num_timesteps)})
    if fmt == "npz":
        return policy.save(out)
    from dasmr.deploy.onnx_policy import save_onnx

    return save_onnx(policy, out)
