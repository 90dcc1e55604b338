"""The reproduction's own refusals, before anything trains (its runs: tests/test_cli.py)."""

import pytest

from dasmr.evaluation.reproduce import reproduce
from dasmr.training.presets import smoke


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"select_at_step": 300}, "a selection step chooses among seeds"),
        (
            {"seeds": (1, 2), "draws": 2},
            "draws retrain the second half of the seed chosen at a selection step",
        ),
        ({"draws": 2}, "draws retrain the second half"),
    ],
)
def test_a_selection_step_and_draws_without_what_they_need_are_refused(tmp_path, kwargs, message):
    with pytest.raises(ValueError, match=message):
        reproduce(smoke(), tmp_path / "report", progress=False, **kwargs)
    assert not (tmp_path / "report").exists()
