"""The exported actor as a plain numpy MLP: observation dict in, deterministic action out.

An export is one ``.npz`` file holding the layers ``W_0, b_0, W_1, b_1, ...`` (ReLU between
them, tanh after the last), the observation keys in the order the network concatenates them with
their sizes, the action bounds and any fixed input features (``networks.goal_frame_features``,
:mod:`dasmr.deploy.input_features`) appended to the concatenated observation before the first
layer. Batch normalisation (CrossQ) is already folded into the weights with its running
statistics, i.e. in inference mode.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from dasmr.deploy.input_features import FEATURE_COUNTS, GoalFrameLayout, append_features

FORMAT = "dasmr-policy-v1"


@dataclass(frozen=True)
class NumpyPolicy:
    """A deterministic policy: tanh(MLP(concat(obs[k] for k in keys))) scaled to the action box
    (with ``input_features``, the MLP reads the concatenation with those features appended)."""

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    observation_keys: tuple[str, ...]
    observation_sizes: tuple[int, ...]
    action_low: np.ndarray
    action_high: np.ndarray
    metadata: dict[str, object]
    """Provenance (algorithm, network sizes, training run) and the env config the policy was
    trained for, as JSON-ready data."""
    input_features: str | None = None
    """Fixed features the network computes from its input: a name of
    :data:`dasmr.deploy.input_features.FEATURE_COUNTS` (``"goal_frame"``,
    ``"goal_frame_obstacle"``) or None."""

    def __post_init__(self) -> None:
        if len(self.weights) != len(self.biases) or not self.weights:
            raise ValueError("a policy needs one bias per weight matrix, and at least one layer")
        if self.input_features is not None and self.input_features not in FEATURE_COUNTS:
            raise ValueError(
                f"unknown input features {self.input_features!r}: this dasmr reads "
                f"{sorted(FEATURE_COUNTS)}: read it with the dasmr version that exported it, or export the "
                "run again with this one"
            )
        extra = FEATURE_COUNTS[self.input_features] if self.input_features is not None else 0
        if self.weights[0].shape[0] != sum(self.observation_sizes) + extra:
            raise ValueError("first layer does not match the observation size")

    @cached_property
    def layout(self) -> GoalFrameLayout:
        """Where the goal-frame features read the concatenated observation (computed once: the
        exploration sampler reads it at every environment step)."""
        return GoalFrameLayout.from_keys(self.observation_keys, self.observation_sizes)

    def features(self, observation: dict[str, np.ndarray]) -> tuple[np.ndarray, bool]:
        """The last hidden layer's activations, shape (n, units), for one observation or a batch,
        and whether it was one."""
        parts = [np.asarray(observation[k], dtype=np.float32) for k in self.observation_keys]
        x = np.concatenate(
            [p.reshape(-1, size) for p, size in zip(parts, self.observation_sizes, strict=True)], axis=1
        )
        if self.input_features is not None:
            x = append_features(x, self.layout, self.input_features, np)
        for w, b in zip(self.weights[:-1], self.biases[:-1], strict=True):
            x = np.maximum(x @ w + b, 0.0)
        return x, parts[0].ndim == 1

    def scale(self, squashed: np.ndarray) -> np.ndarray:
        """Actions in [-1, 1] mapped onto the action box."""
        return self.action_low + 0.5 * (squashed + 1.0) * (self.action_high - self.action_low)

    def action(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """Actions for one observation (shape (2,)) or a batch (shape (n, 2))."""
        x, single = self.features(observation)
        action = self.scale(np.tanh(x @ self.weights[-1] + self.biases[-1]))
        return action[0] if single else action

    def predict(
        self, observation: dict[str, np.ndarray], deterministic: bool = True
    ) -> tuple[np.ndarray, None]:
        """SB3-style predict (always deterministic: the export holds the mean action only)."""
        return self.action(observation), None

    def save(self, path: Path) -> Path:
        """Write the policy as one .npz file."""
        path = Path(path)
        arrays = {f"W_{i}": w for i, w in enumerate(self.weights)}
        arrays |= {f"b_{i}": b for i, b in enumerate(self.biases)}
        header = {
            "format": FORMAT,
            "layers": len(self.weights),
            "observation_keys": list(self.observation_keys),
            "observation_sizes": list(self.observation_sizes),
            "input_features": self.input_features,
            "metadata": self.metadata,
        }
        np.savez_compressed(
            path,
            header=np.array(json.dumps(header)),
            action_low=self.action_low,
            action_high=self.action_high,
            **arrays,
        )
        return path

    @classmethod
    def load(cls, path: Path) -> NumpyPolicy:
        """Read a policy written by :meth:`save` (clear errors for other files)."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no exported policy at {path}")
        try:
            with np.load(path) as data:
                header = json.loads(str(data["header"]))
                if header.get("format") != FORMAT:
                    raise ValueError(f"{path} is not a {FORMAT} export")
                n = header["layers"]
                return cls(
                    weights=tuple(data[f"W_{i}"].astype(np.float32) for i in range(n)),
                    biases=tuple(data[f"b_{i}"].astype(np.float32) for i in range(n)),
                    observation_keys=tuple(header["observation_keys"]),
                    observation_sizes=tuple(header["observation_sizes"]),
                    action_low=data["action_low"].astype(np.float32),
                    action_high=data["action_high"].astype(np.float32),
                    metadata=header["metadata"],
                    input_features=header.get("input_features"),
                )
        except (KeyError, ValueError, OSError) as err:
            raise ValueError(f"{path} is not a readable dasmr policy export: {err}") from err
