"""Training throughput of a preset under different XLA CPU flag sets, side by side.

    python benchmarks/xla_flags.py [--preset fast] [--steps 3000] [--rounds 3]

XLA reads ``XLA_FLAGS`` once, when JAX starts, so each measurement is a fresh child process
(this script with ``--child``): it builds the preset's real model, learns past learning_starts
(buffer fill and JIT compilation, not timed), then times ``--steps`` environment steps of
``model.learn``. The flag sets are cycled round by round so that each sees the same machine load.
Prints the median steps/s per flag set and its ratio to JAX's defaults.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# Name -> XLA_FLAGS value. Every flag here is named in this jaxlib's flag table (`strings
# jaxlib/libjax_common.so | grep '^xla_cpu_'`; jaxlib 0.10.2 no longer accepts `--helpfull`).
FLAG_SETS: dict[str, str] = {
    "default": "",
    "single-thread": "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1",
    "xnn-fusions": "--xla_cpu_experimental_xnn_fusion_type=dot,eltwise,reduce",
    "xnn-graph": "--xla_cpu_experimental_xnn_graph_fusion_mode=XNN_GRAPH_FUSION_MODE_GREEDY",
    "onednn": "--xla_cpu_use_onednn=true",
    "vector-512": "--xla_cpu_prefer_vector_width=512",
    "xnnpack": "--xla_cpu_use_xnnpack=true",
    "ynn-fusions": "--xla_cpu_experimental_ynn_fusion_type=dot,eltwise,reduce",
}


def child(preset_name: str, steps: int) -> None:
    """Measure one flag set (already in this process's environment) and print a JSON line."""
    import jax

    from dasmr.training.presets import preset
    from dasmr.training.train import build_model, make_env

    config = preset(preset_name)
    with tempfile.TemporaryDirectory() as tmp:
        model = build_model(config, make_env(config), Path(tmp) / preset_name)
        model.learn(total_timesteps=config.algo.learning_starts + 4 * config.algo.train_freq)
        start_steps, start = model.num_timesteps, time.perf_counter()
        model.learn(total_timesteps=steps, reset_num_timesteps=False)
        rate = (model.num_timesteps - start_steps) / (time.perf_counter() - start)
    print(json.dumps({"steps_per_s": rate, "backend": jax.default_backend()}))


def measure(name: str, preset_name: str, steps: int) -> float:
    """Run one child under the named flag set and return its steps/s."""
    env = dict(os.environ, XLA_FLAGS=FLAG_SETS[name])
    done = subprocess.run(
        [sys.executable, __file__, "--child", "--preset", preset_name, "--steps", str(steps)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        raise RuntimeError(f"flag set {name!r} failed:\n{done.stderr[-2000:]}")
    return float(json.loads(done.stdout.strip().splitlines()[-1])["steps_per_s"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="fast")
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--sets", nargs="+", choices=sorted(FLAG_SETS), default=list(FLAG_SETS))
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.preset, args.steps)
        return
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    rates: dict[str, list[float]] = {name: [] for name in args.sets}
    for round_index in range(args.rounds):
        for name in args.sets:
            rates[name].append(measure(name, args.preset, args.steps))
            print(f"round {round_index + 1}: {name}: {rates[name][-1]:.1f} steps/s", flush=True)
    reference = statistics.median(rates["default"]) if "default" in rates else None
    print(f"| flag set ({args.preset}) | XLA_FLAGS | steps/s (median) | rounds | vs default |")
    print("|---|---|---|---|---|")
    for name, values in rates.items():
        rate = statistics.median(values)
        ratio = f"{rate / reference:.2f}x" if reference else "-"
        rounds = ", ".join(f"{v:.1f}" for v in values)
        print(f"| {name} | `{FLAG_SETS[name] or '(none)'}` | {rate:.1f} | {rounds} | {ratio} |")


if __name__ == "__main__":
    main()
