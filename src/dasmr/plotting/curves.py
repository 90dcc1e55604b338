"""Training curves from run directories' progress CSVs: success rate and mean episode reward.

Runs sharing a config apart from the seed, the run length, the logging and the validation are drawn
as their mean with a min-max band, up to the shortest run's end. Runs that validated during
training add their validation success rates (the deterministic actor on held-out goals) as dots.
"""

from __future__ import annotations

import csv
import json
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Literal

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import EngFormatter

from dasmr.plotting.scene import save_figure
from dasmr.training.monitor import CSV_NAME
from dasmr.training.rundir import CONFIG
from dasmr.training.validation_log import AVERAGE, CURRENT, VALIDATION_CSV, read_validation_rows


def read_progress(run_dir: Path) -> dict[str, np.ndarray]:
    """The progress CSV of a run as columns."""
    path = Path(run_dir) / CSV_NAME
    if not path.is_file():
        raise FileNotFoundError(f"{run_dir} has no {CSV_NAME}: is it a training run directory?")
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    if not rows:
        raise ValueError(f"{path} holds no rows yet (fewer than 10 episodes trained)")
    return {key: np.array([float(r[key]) for r in rows]) for key in rows[0]}


def _group_key(run_dir: Path) -> str:
    """Runs whose configs differ only by seed, total steps, logging or validation share a key: up
    to the end of the shorter one they are the same learning process."""
    config_path = Path(run_dir) / CONFIG
    if not config_path.is_file():
        return Path(run_dir).name
    config = json.loads(config_path.read_text())
    config.pop("log", None)
    config.pop("validation", None)
    for field in ("seed", "total_timesteps"):
        config.get("algo", {}).pop(field, None)
    return json.dumps(config, sort_keys=True)


XAxis = Literal["steps", "minutes"]
X_COLUMNS: dict[str, tuple[str, float, str]] = {
    "steps": ("steps", 1.0, "environment steps"),
    "minutes": ("wall_time_s", 1 / 60, "training wall-clock [min]"),
}
"""Per x axis: the progress column, its scale and the axis label."""


def plot_curves(
    run_dirs: Sequence[Path],
    out: Path,
    labels: Sequence[str] | None = None,
    x_axis: XAxis = "steps",
    group_seeds: bool = True,
) -> Path:
    """SR [%] and mean episode reward against env steps or training wall-clock (minutes); seeds of
    one config as mean and band up to the shortest one's end, or, with ``group_seeds`` false, every
    run as its own line (a population selected at a step, whose stopped members would cut the
    pick's second half from the band)."""
    if x_axis not in X_COLUMNS:
        raise ValueError(f"x axis must be one of {', '.join(X_COLUMNS)}, got {x_axis!r}")
    column, x_scale, x_label = X_COLUMNS[x_axis]
    if not run_dirs:
        raise ValueError("name at least one run directory")
    groups: dict[str, list[Path]] = defaultdict(list)
    for run in run_dirs:
        groups[_group_key(Path(run)) if group_seeds else str(run)].append(Path(run))
    if labels is not None and len(labels) != len(groups):
        per = "configuration" if group_seeds else "run"
        order = "of first appearance (runs differing only by seed share one)" if group_seeds else "given"
        raise ValueError(
            f"got {len(labels)} labels for {len(groups)} {per}(s): "
            f"give one label per {per}, in the order {order}"
        )
    fig, (ax_sr, ax_r) = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
    for i, runs in enumerate(groups.values()):
        label = labels[i] if labels is not None else runs[0].name
        data = [read_progress(r) for r in runs]
        for ax, key, scale in ((ax_sr, "success_rate", 100.0), (ax_r, "mean_reward", 1.0)):
            if len(data) == 1:
                (line,) = ax.plot(x_scale * data[0][column], scale * data[0][key], lw=1.2, label=label)
            else:
                grid = np.linspace(0, min(x_scale * d[column].max() for d in data), 200)
                values = np.array([np.interp(grid, x_scale * d[column], scale * d[key]) for d in data])
                (line,) = ax.plot(grid, values.mean(axis=0), lw=1.2, label=f"{label} (n={len(data)})")
                band = (values.min(axis=0), values.max(axis=0))
                ax.fill_between(grid, *band, color=line.get_color(), alpha=0.2)
            if ax is ax_sr:
                _validation_dots(ax_sr, runs, x_axis, line.get_color())
    ax_sr.set_ylabel("success rate [%]\n(lines: training, last 100 ep.;\no: validation, x: averaged actor)")
    ax_sr.set_ylim(0, 100)
    ax_r.set_ylabel("mean episode reward, last 100 episodes")
    for ax in (ax_sr, ax_r):
        ax.set_xlabel(x_label)
        ax.grid(alpha=0.3)
        if x_axis == "steps":
            ax.xaxis.set_major_formatter(EngFormatter(sep=""))  # 100k, not 100000 run into its neighbours
    ax_sr.legend(fontsize=7)
    return save_figure(fig, out)


def _validation_dots(ax: plt.Axes, runs: Sequence[Path], x_axis: XAxis, color: str) -> None:
    """Each run's validation success rates, where it has a validation.csv: dots for the current
    actor, crosses for its moving average (``validation.average_decay``)."""
    for run in runs:
        rows = read_validation_rows(Path(run) / VALIDATION_CSV)
        for actor, marker in ((CURRENT, "o"), (AVERAGE, "x")):
            mine = [r for r in rows if r.actor == actor]
            x = [r.steps if x_axis == "steps" else r.wall_time_s / 60 for r in mine]
            ax.plot(x, [r.success_rate for r in mine], marker, ms=3, color=color, alpha=0.8)
