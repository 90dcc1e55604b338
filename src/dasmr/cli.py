"""The ``dasmr`` command line: thin wrappers over the library's functions, no logic of its own."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from dasmr.evaluation.campaign import Candidate


def _train(args: argparse.Namespace) -> int:
    from dasmr.training.config import apply_overrides
    from dasmr.training.presets import preset
    from dasmr.training.train import device_summary, train

    if args.resume is not None:
        run_dir = Path(args.resume)
        config = None
    else:
        config = apply_overrides(preset(args.preset), args.set)
        run_dir = Path(args.run_dir or f"runs/{args.preset}-s{config.algo.seed}")
    print(f"dasmr train: {run_dir} on {device_summary()}", file=sys.stderr)
    if args.total_steps is not None and args.resume is None:
        raise ValueError(
            "--total-steps extends a run given with --resume; for a new run use --set algo.total_timesteps=N"
        )
    result = train(
        config,
        run_dir,
        resume=args.resume is not None,
        force=args.force,
        progress=not args.no_progress,
        total_timesteps=args.total_steps,
        overrides=args.set if args.resume is not None else (),
    )
    state = "finished" if result.finished else f"stopped by {result.stop_reason}"
    print(
        f"{state} at step {result.steps}; resume with: dasmr train --resume {run_dir}"
        if not result.finished
        else f"{state} at step {result.steps}: {run_dir / 'model.zip'}"
    )
    return 0 if result.finished else 130


def _fork(args: argparse.Namespace) -> int:
    from dasmr.training.fork import fork_run
    from dasmr.training.rundir import RESUME_SETTINGS

    result = fork_run(Path(args.run), Path(args.dest), args.step)
    best = "with its best model" if result.has_best_model else "without a best model (none validated by then)"
    print(f"forked {args.run} at step {result.step} into {result.run_dir}, {best}")
    print(
        f"continue it with: dasmr train --resume {result.run_dir} [--set SETTING=VALUE ...] "
        f"(settings: {', '.join(RESUME_SETTINGS)})"
    )
    return 0


def _exported(args: argparse.Namespace) -> list[Candidate]:
    """The --policy files and, with --pretrained, the shipped policy, as evaluation candidates."""
    from dasmr.evaluation.campaign import candidate_from_export

    candidates = [candidate_from_export(Path(p)) for p in args.policy]
    if args.pretrained:
        from dasmr.pretrained import DEFAULT, pretrained_path

        candidates.append(candidate_from_export(pretrained_path(), label=f"pretrained-{DEFAULT}"))
    return candidates


def _evaluate(args: argparse.Namespace) -> int:
    from dasmr.evaluation.campaign import candidate_from_run, evaluate_candidates, planner_candidate

    if args.stochastic and (args.pretrained or args.policy or args.planner):
        raise ValueError(
            "--stochastic samples the actions of a run's SBX model; exports and the planner are "
            "deterministic only: evaluate them in a separate call without --stochastic"
        )
    candidates = [candidate_from_run(Path(r), args.stochastic, args.best) for r in args.runs]
    candidates += _exported(args)
    if args.planner:
        candidates.append(planner_candidate())
    if not candidates:
        raise ValueError("name at least one RUN_DIR to evaluate (or --pretrained, --policy, --planner)")
    lengths = None
    if args.feasible_spl:
        from dasmr.planning.reference import feasible_lengths

        lengths = feasible_lengths
    _, table = evaluate_candidates(
        candidates,
        Path(args.out),
        args.goals,
        args.episodes,
        args.unseen_seed,
        args.goal_file,
        args.grid,
        lengths,
        args.workers,
    )
    print(table)
    print(f"episodes, metrics.json and table.md written to {args.out}")
    return 0


def _plot(args: argparse.Namespace) -> int:
    if args.kind == "icr":
        from dasmr.plotting.icr import plot_icr
        from dasmr.robot.params import RobotParams

        out = plot_icr(RobotParams(), args.v, args.omega, Path(args.out or "icr.png"))
    elif args.kind == "curves":
        from dasmr.plotting.curves import plot_curves

        labels = args.labels.split(",") if args.labels else None
        runs = [Path(p) for p in args.paths]
        out = plot_curves(
            runs, Path(args.out or "curves.png"), labels, x_axis=args.x, group_seeds=not args.each_run
        )
    else:
        from dasmr.evaluation.evaluate import load_goal_set

        if len(args.paths) != 1:
            raise ValueError(f"plot {args.kind} takes one evaluated goal-set folder")
        episodes, env_config = load_goal_set(Path(args.paths[0]))
        default = Path(args.paths[0]) / f"{args.kind}.png"
        if args.kind == "goalmap":
            from dasmr.plotting.goalmap import plot_goalmap

            out = plot_goalmap(episodes, env_config, Path(args.out or default))
        else:
            from dasmr.plotting.trajectories import plot_episodes, plot_overlay

            if args.overlay:
                out = plot_overlay(episodes, env_config, Path(args.out or default))
            else:
                chosen = [episodes[i] for i in _indices(args.episodes, len(episodes))]
                out = plot_episodes(chosen, env_config, Path(args.out or default))
    print(f"wrote {out}")
    return 0


def _indices(text: str, count: int) -> list[int]:
    indices = [int(i) for i in text.split(",") if i.strip()]
    bad = [i for i in indices if not 0 <= i < count]
    if bad or not indices:
        raise ValueError(f"--episodes must list indices in 0..{count - 1}, got {text!r}")
    return indices


def _render(args: argparse.Namespace) -> int:
    from dasmr.evaluation.campaign import candidate_from_run
    from dasmr.evaluation.video import render_episode

    candidates = ([candidate_from_run(Path(args.run), best=args.best)] if args.run else []) + _exported(args)
    if len(candidates) != 1:
        raise ValueError("render takes exactly one of RUN_DIR, --pretrained or --policy FILE")
    candidate = candidates[0]
    out, summary = render_episode(candidate.policy, candidate.env_config, tuple(args.goal), Path(args.out))
    print(f"wrote {out}: {summary}")
    return 0


def _export(args: argparse.Namespace) -> int:
    from dasmr.deploy.export import export_run

    out = export_run(Path(args.run), args.format, Path(args.out) if args.out else None, args.best)
    print(f"wrote {out}")
    return 0


def _plan(args: argparse.Namespace) -> int:
    from dasmr.planning.episode import plan_and_drive

    summary = plan_and_drive(tuple(args.goal), Path(args.out) if args.out else None)
    for key, value in summary.items():
        print(f"{key}: {value}")
    return 0 if summary["planned"] else 1


def _reproduce(args: argparse.Namespace) -> int:
    from dasmr.evaluation.reproduce import reproduce
    from dasmr.training.config import apply_overrides
    from dasmr.training.population import MemberFailedError
    from dasmr.training.presets import preset

    if args.seeds and any(item.startswith("algo.seed=") for item in args.set):
        raise ValueError("--seeds gives every run its seed: leave out --set algo.seed=N")
    if args.select_at is not None and not args.seeds:
        raise ValueError("--select-at chooses among seeds: give two or more with --seeds")
    if args.draws != 1 and args.select_at is None:
        raise ValueError("--draws retrains the second half of the run chosen by --select-at: give both")
    config = apply_overrides(preset(args.preset), args.set)
    try:
        report = reproduce(
            config,
            Path(args.out or f"reports/{args.preset}"),
            args.episodes,
            progress=not args.no_progress,
            seeds=args.seeds or (),
            select_at_step=args.select_at,
            draws=args.draws,
        )
    except MemberFailedError as err:  # only a population raises it, so only here is it caught
        print(f"dasmr reproduce: error: {err}", file=sys.stderr)
        return 1
    if not report.finished:
        print(f"training stopped; run the same command again to resume ({report.folder})")
        return 130
    print(report.table)
    if args.seeds:
        print(f"kept {report.kept_run} of seeds {', '.join(map(str, args.seeds))} (population.json)")
    print(f"report written to {report.folder}")
    return 0


def _policy_arguments(parser: argparse.ArgumentParser, verb: str) -> None:
    parser.add_argument(
        "--pretrained", action="store_true", help=f"{verb} the policy shipped with the package (no training)"
    )
    parser.add_argument(
        "--policy",
        action="append",
        default=[],
        type=Path,
        metavar="FILE",
        help=f"{verb} an exported policy (dasmr export --format npz; repeatable)",
    )


def _best_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--best",
        action="store_true",
        help="use the run's best validated model (best_model.zip) instead of its final one",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    from dasmr.training.presets import PRESETS
    from dasmr.training.rundir import RESUME_SETTINGS

    parser = argparse.ArgumentParser(prog="dasmr", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    t = sub.add_parser("train", help=f"train a policy (presets: {', '.join(PRESETS)})")
    t.add_argument("--preset", default="paper", help=f"{' | '.join(PRESETS)} (default: paper)")
    t.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.FIELD=VALUE",
        help="override a config field, e.g. --set algo.total_timesteps=50000 "
        "--set networks.critic_units=[512,512] (repeatable); with --resume only "
        f"{', '.join(RESUME_SETTINGS)}",
    )
    t.add_argument("--run-dir", help="where the run goes (default: runs/<preset>-s<seed>)")
    t.add_argument("--resume", metavar="RUN_DIR", help="continue a run from its newest checkpoint")
    t.add_argument(
        "--total-steps",
        type=int,
        metavar="N",
        help="with --resume: train the run on to N steps in all (also a finished run)",
    )
    t.add_argument("--force", action="store_true", help="delete an existing run directory first")
    t.add_argument("--no-progress", action="store_true", help="no progress bar")
    t.set_defaults(func=_train)

    f = sub.add_parser(
        "fork", help="a new run directory that continues a run from one of its checkpoints (ablations)"
    )
    f.add_argument("run", metavar="RUN_DIR")
    f.add_argument("dest", metavar="NEW_RUN_DIR", help="the fork (must not exist)")
    f.add_argument(
        "--step", type=int, metavar="N", help="the step of a kept checkpoint (default: the newest)"
    )
    f.set_defaults(func=_fork)

    e = sub.add_parser("evaluate", help="evaluate runs on seen/unseen goals (the paper's Table II)")
    e.add_argument("runs", nargs="*", metavar="RUN_DIR")
    _policy_arguments(e, "also evaluate")
    e.add_argument("--goals", default="both", help="seen | unseen | both | none (default: both)")
    e.add_argument("--episodes", type=int, default=100, help="episodes per goal set (default 100)")
    e.add_argument("--unseen-seed", type=int, default=2024, help="seed of the unseen goals")
    e.add_argument("--goal-file", type=Path, help="also evaluate on goals from a CSV/JSON file")
    e.add_argument("--out", default="reports/eval", help="output folder (default reports/eval)")
    e.add_argument(
        "--grid",
        type=float,
        metavar="SPACING_M",
        help="also evaluate a grid of goals over the goal region and a margin",
    )
    e.add_argument(
        "--planner", action="store_true", help="also evaluate the classical Reeds-Shepp planner + tracker"
    )
    e.add_argument(
        "--feasible-spl",
        action="store_true",
        help="add spl_feasible: SPL against the planner's shortest feasible path (cached)",
    )
    e.add_argument(
        "--stochastic",
        action="store_true",
        help="sample each RUN_DIR's actions (the exploring actor) instead of taking their mode; "
        "results go to <run>-stochastic",
    )
    e.add_argument(
        "--workers",
        type=int,
        help="processes rolling the goal sets out side by side (default: one per CPU core)",
    )
    _best_argument(e)
    e.set_defaults(func=_evaluate)

    p = sub.add_parser("plot", help="figures from saved results (never runs the simulator)")
    p.add_argument("kind", choices=["trajectories", "icr", "curves", "goalmap"])
    p.add_argument(
        "paths", nargs="*", help="trajectories/goalmap: an evaluated goal-set folder; curves: run directories"
    )
    p.add_argument("--v", type=float, default=0.5, help="icr: speed command [m/s]")
    p.add_argument("--omega", type=float, default=0.5, help="icr: yaw-rate command [rad/s]")
    p.add_argument("--episodes", default="0,1,2", help="trajectories: episode indices (0,1,2)")
    p.add_argument("--overlay", action="store_true", help="trajectories: all paths in one panel")
    p.add_argument(
        "--x", choices=["steps", "minutes"], default="steps", help="curves: x axis, env steps or wall-clock"
    )
    p.add_argument(
        "--labels", help="curves: legend labels, one per configuration, comma-separated (default: run names)"
    )
    p.add_argument(
        "--each-run",
        action="store_true",
        help="curves: every run as its own line, not seeds of one configuration as mean and band "
        "(for a population selected at a step, whose stopped members end the band there)",
    )
    p.add_argument("--out", help="output file (.png, .svg or .pdf)")
    p.set_defaults(func=_plot)

    r = sub.add_parser("render", help="headless video of one episode")
    r.add_argument("run", nargs="?", metavar="RUN_DIR")
    _policy_arguments(r, "render")
    r.add_argument("--goal", type=float, nargs=2, required=True, metavar=("X", "Y"))
    r.add_argument("--out", default="episode.gif", help="episode.gif or episode.mp4")
    _best_argument(r)
    r.set_defaults(func=_render)

    x = sub.add_parser("export", help="the deterministic policy alone, runnable without JAX/SBX")
    x.add_argument("run", metavar="RUN_DIR")
    x.add_argument("--format", choices=["npz", "onnx"], default="npz")
    x.add_argument("--out", help="output file (default: RUN_DIR/policy.npz or policy.onnx)")
    _best_argument(x)
    x.set_defaults(func=_export)

    n = sub.add_parser("plan", help="plan a Reeds-Shepp path to a goal and drive it in the env")
    n.add_argument("--goal", type=float, nargs=2, required=True, metavar=("X", "Y"))
    n.add_argument("--out", help="also write the trajectory figure here (.png/.svg/.pdf)")
    n.set_defaults(func=_plan)

    q = sub.add_parser("reproduce", help="train a preset, evaluate seen/unseen, write a report")
    q.add_argument("--preset", default="fast", help=f"{' | '.join(PRESETS)} (default: fast)")
    q.add_argument("--set", action="append", default=[], metavar="SECTION.FIELD=VALUE")
    q.add_argument("--episodes", type=int, default=100, help="episodes per goal set")
    q.add_argument("--out", help="report directory (default: reports/<preset>)")
    q.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        metavar="SEED",
        help="train one run per seed side by side (one group of CPU cores each; with more seeds "
        "than cores they share the cores, single-threaded) and report the one that validated "
        "best, e.g. --seeds 9527 5 on a 2-core machine",
    )
    q.add_argument(
        "--select-at",
        type=int,
        metavar="STEP",
        help="with --seeds: train the runs side by side to STEP only, then the one that validated "
        "best by then on alone to the end, on all the cores, e.g. --select-at 250000 for fast",
    )
    q.add_argument(
        "--draws",
        type=int,
        default=1,
        metavar="N",
        help="with --select-at: train the chosen run on in N draws side by side (forks at the "
        "selection with different random streams, one group of cores each) and report the one "
        "that validated best, e.g. --draws 2 on a 2-core machine (default: 1)",
    )
    q.add_argument("--no-progress", action="store_true")
    q.set_defaults(func=_reproduce)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``dasmr`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileExistsError, FileNotFoundError) as err:
        print(f"dasmr {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
