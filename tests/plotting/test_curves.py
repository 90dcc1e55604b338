"""Which runs the training-curve plot draws as one configuration (mean and band over seeds)."""

from dasmr.configio import write_json
from dasmr.plotting.curves import _group_key
from dasmr.training.config import apply_overrides
from dasmr.training.monitor import CSV_FIELDS
from dasmr.training.presets import fast


def _run_with_progress(folder, config, last_step):
    """A run directory with its config and a progress row every 8000 steps to ``last_step``."""
    folder.mkdir()
    write_json(folder / "config.json", config)
    rows = [",".join(CSV_FIELDS)]
    rows += [f"{s},{s // 800},{s / 100},-500,0.5,0,0,800" for s in range(8000, last_step + 1, 8000)]
    (folder / "progress.csv").write_text("\n".join(rows) + "\n")
    return folder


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


def test_step_axis_ticks_read_in_thousands(tmp_path, monkeypatch):
    import dasmr.plotting.curves as curves

    run = _run_with_progress(tmp_path / "run", fast(), 400000)
    figures = []
    monkeypatch.setattr(curves, "save_figure", lambda fig, out: figures.append(fig) or out)
    curves.plot_curves([run], tmp_path / "curves.png")
    (fig,) = figures
    fig.canvas.draw()
    labels = [t.get_text() for t in fig.axes[0].get_xticklabels() if t.get_text()]
    curves.plt.close(fig)
    assert "200k" in labels, labels
    assert all(len(text) <= 4 for text in labels), labels


def test_validation_of_the_averaged_actor_is_drawn_apart(tmp_path, monkeypatch):
    import dasmr.plotting.curves as curves
    from dasmr.training.validation_log import AVERAGE, CURRENT, ValidationLog, ValidationRow

    run = _run_with_progress(tmp_path / "run", fast(), 16000)
    log = ValidationLog(run)
    for steps, actor, sr in ((8000, CURRENT, 40.0), (8000, AVERAGE, 60.0), (16000, CURRENT, 50.0)):
        log.add(ValidationRow(steps, 1.0, sr, 0.3, 0.4, 0.0, 0.0, actor))
    figures = []
    monkeypatch.setattr(curves, "save_figure", lambda fig, out: figures.append(fig) or out)
    curves.plot_curves([run], tmp_path / "curves.png")
    (fig,) = figures
    marked = {
        line.get_marker(): list(line.get_ydata())
        for line in fig.axes[0].get_lines()
        if line.get_marker() != "None"
    }
    curves.plt.close(fig)
    assert marked == {"o": [40.0, 50.0], "x": [60.0]}


def test_a_stopped_member_ends_the_band_unless_runs_are_drawn_apart(tmp_path, monkeypatch):
    import dasmr.plotting.curves as curves

    kept = _run_with_progress(tmp_path / "run-s1", apply_overrides(fast(), ["algo.seed=1"]), 496000)
    stopped = _run_with_progress(tmp_path / "run-s2", apply_overrides(fast(), ["algo.seed=2"]), 248000)
    figures = []
    monkeypatch.setattr(curves, "save_figure", lambda fig, out: figures.append(fig) or out)
    curves.plot_curves([kept, stopped], tmp_path / "band.png")
    curves.plot_curves(
        [kept, stopped], tmp_path / "apart.png", ["run-s1 (kept)", "run-s2"], group_seeds=False
    )
    band, apart = (
        [line for line in fig.axes[0].get_lines() if line.get_marker() == "None"] for fig in figures
    )
    legends = [[t.get_text() for t in fig.axes[0].get_legend().get_texts()] for fig in figures]
    for fig in figures:
        curves.plt.close(fig)
    assert len(band) == 1 and max(band[0].get_xdata()) == 248000
    assert [max(line.get_xdata()) for line in apart] == [496000, 248000]
    assert legends == [["run-s1 (n=2)"], ["run-s1 (kept)", "run-s2"]]
