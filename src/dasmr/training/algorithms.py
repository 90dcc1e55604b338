"""The SBX algorithms runs train with, and the CrossQ whose step size can follow a schedule."""

from __future__ import annotations

from operator import attrgetter
from typing import Any

import optax
from sbx import SAC, CrossQ
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from dasmr.training.config import AlgoConfig
from dasmr.training.critic_target import CriticTargetPessimism
from dasmr.training.exploration import NumpyExploration

# Re-exported: model zips saved before session 9 pickled their schedule under this module.
from dasmr.training.schedule import LinearAnneal as LinearAnneal
from dasmr.training.schedule import late_applies, learning_rate_schedule

ALGORITHMS: dict[str, type[OffPolicyAlgorithm]] = {"crossq": CrossQ, "sac": SAC}
"""``algo.algorithm`` -> its SBX class: what loads any model of that algorithm for inference (the
zips of the training classes below load as these)."""

CROSSQ_ADAM_B1 = 0.5
"""The Adam b1 SBX's CrossQ policy picks for itself (the CrossQ paper's); kept when its optimiser
is rebuilt with an injectable step size."""


def _injectable_adam() -> dict[str, Any]:
    """Policy kwargs of an Adam whose step size lives in its state (SBX CrossQ's b1 kept)."""
    return {
        "optimizer_class": optax.inject_hyperparams(optax.adam),
        "optimizer_kwargs": {"b1": CROSSQ_ADAM_B1},
    }


class LateUpdateSettings:
    """Mixin for SBX's SAC and CrossQ: from a step on, every update phase uses a late entropy target
    (``target_entropy_late``, steering the learned entropy coefficient), a late discount factor
    (``gamma_late``), a late share of relabelled samples in each batch (``her_ratio_late``, for a
    HER replay buffer) and, for CrossQ, a late critic-target pessimism
    (``critic_target_pessimism_late``, :class:`CriticTargetPessimism`) instead of those the model
    was built with. SBX passes ``self.target_entropy`` and ``self.gamma`` (as its array of
    discounts) to its jitted update as traced values, so a switch costs no recompile; SB3's HER
    buffer reads its ``her_ratio`` at every sample; a new pessimism compiles its update once. The
    attributes are set by ``set_step_settings()`` from the config and never saved: the model and
    its buffer keep their own values, and a model loaded elsewhere trains with those."""

    target_entropy_late: float | None = None
    """[nats] The late target; None: the model's own ``target_entropy`` throughout."""
    target_entropy_late_step: int | None = None
    """Environment step from which updates use ``target_entropy_late``."""
    gamma_late: float | None = None
    """The late discount factor; None: the model's own ``gamma`` throughout."""
    gamma_late_step: int | None = None
    """Environment step from which updates use ``gamma_late``."""
    her_ratio_late: float | None = None
    """The late share of each batch that HER relabels; None: the buffer's own ``her_ratio``."""
    her_ratio_late_step: int | None = None
    """Environment step from which updates sample with ``her_ratio_late``."""
    critic_target_pessimism_late: float | None = None
    """[0 to 1] The late critic-target pessimism (CrossQ); None: the run-long one."""
    critic_target_pessimism_late_step: int | None = None
    """Environment step from which updates bootstrap with ``critic_target_pessimism_late``."""
    _LATE = (
        ("target_entropy", "target_entropy_late", "target_entropy_late_step"),
        ("gamma", "gamma_late", "gamma_late_step"),
        ("replay_buffer.her_ratio", "her_ratio_late", "her_ratio_late_step"),
        ("critic_target_pessimism", "critic_target_pessimism_late", "critic_target_pessimism_late_step"),
    )
    """(the attribute it replaces, dotted from the model; its late value; the step the late value
    starts at)."""
    # Provided by the SB3 algorithm class this is mixed into.
    num_timesteps: int
    target_entropy: float
    gamma: float
    replay_buffer: ReplayBuffer | None

    def train(self, gradient_steps: int, batch_size: int) -> None:
        """SBX's update phase, with the entropy target, discount and HER share of this step."""
        replaced: list[tuple[object, str, object]] = []
        for path, late_name, start_name in self._LATE:
            late, start = getattr(self, late_name), getattr(self, start_name)
            if late_applies(self.num_timesteps, late, start):
                owner_path, _, name = path.rpartition(".")
                owner = attrgetter(owner_path)(self) if owner_path else self
                replaced.append((owner, name, getattr(owner, name)))
                setattr(owner, name, late)
        try:
            super().train(gradient_steps, batch_size)  # type: ignore[misc]
        finally:
            for owner, name, value in replaced:  # what the model and buffer save stays their own
                setattr(owner, name, value)

    def _excluded_save_params(self) -> list[str]:
        late = [name for _, *names in self._LATE for name in names]
        return [*super()._excluded_save_params(), *late]  # type: ignore[misc]


class ExploringCrossQ(NumpyExploration, LateUpdateSettings, CriticTargetPessimism, CrossQ):
    """SBX's CrossQ drawing its exploration actions in numpy (:class:`NumpyExploration`), with
    late update settings (:class:`LateUpdateSettings`) and a critic target between the critics'
    minimum and mean (:class:`CriticTargetPessimism`)."""


class ExploringSAC(NumpyExploration, LateUpdateSettings, SAC):
    """SBX's SAC drawing its exploration actions in numpy (:class:`NumpyExploration`), with
    late update settings (:class:`LateUpdateSettings`)."""


TRAINING_ALGORITHMS: dict[str, type[OffPolicyAlgorithm]] = {"crossq": ExploringCrossQ, "sac": ExploringSAC}
"""``algo.algorithm`` -> the class a run with a constant step size trains and resumes with."""


class ScheduledCrossQ(ExploringCrossQ):
    """SBX's CrossQ whose actor and critic step sizes follow ``learning_rate`` when it is a
    schedule.

    SBX 0.28's CrossQ builds its Adam optimisers at ``lr_schedule(1)`` and never changes them,
    where its SAC applies the schedule before every update phase; this applies SAC's rule. Its
    optimisers must hold the step size in their state: build it with :func:`scheduled_lr_kwargs`.
    It also loads checkpoints of plain CrossQ runs (a constant-rate run given a schedule when
    resumed), wrapping their Adam states: moments and step count carry over.
    """

    @classmethod
    def load(cls, *args: Any, **kwargs: Any) -> ScheduledCrossQ:  # type: ignore[override]
        """SB3's ``load``, with the optimisers made injectable where the checkpoint's are not."""
        model = super().load(*args, **kwargs)
        model._inject_step_sizes()
        return model

    def _inject_step_sizes(self) -> None:
        adam = _injectable_adam()
        for name in ("actor_state", "qf_state"):
            state = getattr(self.policy, name)
            if hasattr(state.opt_state, "hyperparams"):
                continue
            tx = adam["optimizer_class"](learning_rate=self.lr_schedule(1.0), **adam["optimizer_kwargs"])
            # inject_hyperparams(adam) wraps the very state optax.adam keeps, so it slots in.
            opt_state = tx.init(state.params)._replace(inner_state=state.opt_state)
            setattr(self.policy, name, state.replace(tx=tx, opt_state=opt_state))
            self.policy_kwargs = {**self.policy_kwargs, **adam}  # what its saves record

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
    return TRAINING_ALGORITHMS[algo.algorithm]


def scheduled_lr_kwargs(algo: AlgoConfig) -> dict[str, Any]:
    """Constructor arguments for the config's learning rate (:func:`learning_rate_schedule`),
    with the injectable Adam that :class:`ScheduledCrossQ` needs when it anneals (SBX's SAC
    injects its own)."""
    kwargs: dict[str, Any] = {"learning_rate": learning_rate_schedule(algo)}
    if algo.algorithm == "crossq" and algo.learning_rate_final is not None:
        kwargs["policy_kwargs"] = _injectable_adam()
    return kwargs
