"""Exported policies act like the SBX model (to 1e-5) without JAX or SBX."""

import subprocess
import sys

import numpy as np
import pytest

from dasmr.cli import main
from dasmr.deploy.numpy_policy import NumpyPolicy
from dasmr.deploy.onnx_policy import OnnxPolicy
from dasmr.training.loading import load_run_model


def random_observations(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        "achieved_goal": rng.uniform(-4, 4, (n, 2)).astype(np.float32),
        "desired_goal": rng.uniform(-4, 4, (n, 2)).astype(np.float32),
        "observation": (rng.normal(size=(n, 16)) * 2).astype(np.float32),
    }


@pytest.fixture(scope="module")
def exports(smoke_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("export")
    assert main(["export", str(smoke_run), "--format", "npz", "--out", str(out / "p.npz")]) == 0
    assert main(["export", str(smoke_run), "--format", "onnx", "--out", str(out / "p.onnx")]) == 0
    return out


def test_npz_and_onnx_match_sbx_to_1e5(smoke_run, exports):
    model = load_run_model(smoke_run)
    obs = random_observations(2000)
    expected, _ = model.predict(obs, deterministic=True)
    numpy_actions, _ = NumpyPolicy.load(exports / "p.npz").predict(obs)
    onnx_actions, _ = OnnxPolicy(exports / "p.onnx").predict(obs)
    assert np.abs(numpy_actions - expected).max() < 1e-5
    assert np.abs(onnx_actions - expected).max() < 1e-5
    single = {k: v[0] for k, v in obs.items()}
    assert np.abs(NumpyPolicy.load(exports / "p.npz").predict(single)[0] - expected[0]).max() < 1e-5


def test_export_holds_no_critic_and_carries_its_task(exports):
    policy = NumpyPolicy.load(exports / "p.npz")
    assert [w.shape for w in policy.weights] == [(20, 32), (32, 32), (32, 2)]  # the actor only
    assert policy.metadata["env"]["max_episode_steps"] == 100
    assert (exports / "p.npz").stat().st_size < 20_000


def test_numpy_policy_runs_without_jax_or_sbx(exports):
    code = (
        "import sys, numpy as np\n"
        "from dasmr.deploy.numpy_policy import NumpyPolicy\n"
        f"p = NumpyPolicy.load({str(exports / 'p.npz')!r})\n"
        "a, _ = p.predict({'achieved_goal': np.zeros(2), 'desired_goal': np.ones(2), "
        "'observation': np.zeros(16)})\n"
        "assert a.shape == (2,)\n"
        "assert not any(m.split('.')[0] in ('jax', 'sbx', 'torch') for m in sys.modules), 'heavy import'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_export_refuses_to_overwrite(smoke_run, exports, capsys):
    before = (exports / "p.npz").read_bytes()
    assert main(["export", str(smoke_run), "--out", str(exports / "p.npz")]) == 2
    assert "already exists" in capsys.readouterr().err
    assert (exports / "p.npz").read_bytes() == before


def test_bad_export_file(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, x=np.zeros(2))
    with pytest.raises(ValueError, match="not a readable dasmr policy export"):
        NumpyPolicy.load(bad)


def test_sac_baseline_actor_exports_too(tmp_path):
    from dasmr.deploy.export import export_policy
    from dasmr.training.config import apply_overrides
    from dasmr.training.presets import smoke
    from dasmr.training.train import build_model, make_env

    config = apply_overrides(smoke(), ["algo.algorithm=sac", "her.enabled=false", "env.reward_type=dense"])
    model = build_model(config, make_env(config), tmp_path)
    obs = random_observations(500, seed=1)
    expected, _ = model.predict(obs, deterministic=True)
    actions, _ = export_policy(model, {}).predict(obs)
    assert np.abs(actions - expected).max() < 1e-5
