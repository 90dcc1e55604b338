"""The SBX algorithms runs train with, and the learning-rate schedule SBX's CrossQ lacks."""

from __future__ import annotations

from typing import Any

import optax
from sbx import SAC, CrossQ
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.utils import LinearSchedule

from dasmr.training.config import AlgoConfig

ALGORITHMS: dict[str, type[OffPolicyAlgorithm]] = {"crossq": CrossQ, "sac": SAC}
"""``algo.algorithm`` -> its SBX class: what a constant-rate run trains with, and what loads any
model of that algorithm for inference (a :class:`ScheduledCrossQ` zip loads as plain CrossQ)."""

CROSSQ_ADAM_B1 = 0.5
"""The Adam b1 SBX's CrossQ policy picks for itself (the CrossQ paper's); kept when its optimiser
is rebuilt with an injectable step size."""


class ScheduledCrossQ(CrossQ):
    """SBX's CrossQ whose actor and critic step sizes follow ``learning_rate`` when it is a
    schedule.

    SBX 0.28's CrossQ builds its Adam optimisers at ``lr_schedule(1)`` and never changes them,
    where its SAC applies the schedule before every update phase; this applies SAC's rule. Its
    optimisers must hold the step size in their state: build it with :func:`scheduled_lr_kwargs`.
    """

    def train(self, gradient_steps: int, batch_size: int) -> None:
        self._update_learning_rate(
            [self.policy.actor_state.opt_state, self.policy.qf_state.opt_state],
            learning_rate=self.lr_schedule(self._current_progress_remaining),
        )
        super().train(gradient_steps, batch_size)


def algorithm_class(algo: AlgoConfig) -> type[OffPolicyAlgorithm]:
    """The SBX class that trains (and resumes) a run with this algorithm config."""
    if algo.algorithm == "crossq" and algo.learning_rate_final is not None:
        return ScheduledCrossQ
    return ALGORITHMS[algo.algorithm]


def scheduled_lr_kwargs(algo: AlgoConfig) -> dict[str, Any]:
    """Constructor arguments for the config's learning rate: the constant ``learning_rate``, or a
    linear anneal from it to ``learning_rate_final`` over the run, with the injectable Adam that
    :class:`ScheduledCrossQ` needs (SBX's SAC injects its own)."""
    if algo.learning_rate_final is None:
        return {"learning_rate": algo.learning_rate}
    kwargs: dict[str, Any] = {
        "learning_rate": LinearSchedule(algo.learning_rate, algo.learning_rate_final, end_fraction=1.0)
    }
    if algo.algorithm == "crossq":
        kwargs["policy_kwargs"] = {
            "optimizer_class": optax.inject_hyperparams(optax.adam),
            "optimizer_kwargs": {"b1": CROSSQ_ADAM_B1},
        }
    return kwargs
