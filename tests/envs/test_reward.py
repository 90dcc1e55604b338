"""The reward of eq. (5): terms, precedence, batching (pure functions, no simulator)."""

import numpy as np
import pytest

from dasmr.envs import EnvConfig
from dasmr.envs.reward import compute_reward, reward_terms

C = EnvConfig()
DENSE = EnvConfig(reward_type="dense")


@pytest.mark.parametrize(
    ("distance", "collision", "oob", "expected"),
    [
        (1.0, False, False, -1.0),
        (0.15, False, False, 1.0),  # within d_th includes the boundary
        (0.1500001, False, False, -1.0),
        (0.1, True, False, -10.0),  # collision beats reaching
        (1.0, True, False, -10.0),
        (0.1, False, True, -100.0),  # leaving P beats everything
        (1.0, True, True, -100.0),
    ],
)
def test_sparse_precedence(distance, collision, oob, expected):
    terms = reward_terms(C, np.float64(distance), collision, oob)
    assert sum(terms.values()) == expected
    assert sum(1 for t in terms.values() if t != 0) == 1


def test_dense_adds_penalties_to_negative_distance():
    terms = reward_terms(DENSE, np.float64(1.5), True, False)
    assert sum(terms.values()) == pytest.approx(-11.5)
    assert sum(reward_terms(DENSE, np.float64(0.4), False, False).values()) == pytest.approx(-0.4)


def test_compute_reward_batched_reads_flags_from_infos():
    achieved = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0]])
    desired = np.array([[0.1, 0.0], [1.0, 1.0], [3.0, 1.0], [1.0, 1.0]])
    infos = np.array(
        [
            {"collision": False, "out_of_bounds": False},
            {"collision": True, "out_of_bounds": False},
            {"collision": False, "out_of_bounds": False},
            {"collision": False, "out_of_bounds": True},
        ]
    )
    rewards = compute_reward(C, achieved, desired, infos)
    assert rewards.shape == (4,)
    assert rewards.tolist() == [1.0, -10.0, -1.0, -100.0]
    # Without stored infos (copy_info_dict=False) the safety terms are lost: the ablation.
    assert compute_reward(C, achieved, desired, [{}] * 4).tolist() == [1.0, 1.0, -1.0, 1.0]


def test_compute_reward_single_and_2d_batches():
    single = compute_reward(C, np.array([0.0, 0.0]), np.array([0.0, 0.1]), {"collision": True})
    assert float(single) == -10.0
    ag = np.zeros((3, 2, 2))
    infos = np.array([[{"collision": True}, {}]] * 3)
    out = compute_reward(C, ag, ag, infos)
    assert out.shape == (3, 2)
    assert (out[:, 0] == -10).all() and (out[:, 1] == 1).all()
