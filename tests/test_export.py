"""ONNX export (train/export.py, `quadcone_gym.training.export`): the file's actions equal stable-baselines3's
``predict`` on observations of real episodes (max |diff| <= 1e-5), with the normalisation and the action clipping
folded in."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("onnx")
pytest.importorskip("onnxruntime")

from quadcone_gym.training import export

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "train" / "export.py"


def test_the_help_describes_the_script_by_its_docstring() -> None:
    doc = ast.get_docstring(ast.parse(SCRIPT.read_text()), clean=False)
    assert doc is not None and doc.split("\n\n")[0] == export.DESCRIPTION


@pytest.fixture(scope="module", params=["rotor_loss", "robust"])
def exported(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("onnx") / f"{request.param}.onnx"
    info = export.export(ROOT / "models" / request.param / "model.zip", out)
    return out, info


@pytest.mark.slow
def test_parity_with_sb3_predict_on_real_episodes(exported: tuple[Path, dict]) -> None:
    path, info = exported
    obs = export.episode_observations(info["loaded"], info["env_id"], info["env_kwargs"], 1000)
    assert obs.shape == (1000, info["n_obs"]) and np.isfinite(obs).all()
    assert np.ptp(obs, axis=0).max() > 0.1  # the episodes move: not 1000 copies of one start
    onnx_a = export.onnx_actions(path, obs)
    sb3_a = export.sb3_actions(info["loaded"], obs)
    assert onnx_a.shape == (1000, 8) and onnx_a.dtype == np.float32
    assert np.ptp(sb3_a, axis=0).max() > 0.05  # the policy's actions vary over the episodes
    assert float(np.max(np.abs(onnx_a - sb3_a))) <= 1e-5


@pytest.mark.slow
def test_normalisation_and_clipping_are_folded_in(exported: tuple[Path, dict]) -> None:
    """Observations far outside the statistics (normalised past clip_obs) and actions past [-1, 1]: SB3 clips
    both, so must the file; without the statistics it is another controller."""
    path, info = exported
    rng = np.random.default_rng(0)
    obs = (rng.standard_normal((256, info["n_obs"])) * 30.0).astype(np.float32)
    onnx_a = export.onnx_actions(path, obs)
    assert onnx_a.min() >= -1.0 and onnx_a.max() <= 1.0
    assert np.isclose(np.abs(onnx_a), 1.0).any()  # some actions are clipped
    np.testing.assert_allclose(onnx_a, export.sb3_actions(info["loaded"], obs), rtol=0, atol=1e-5)
    raw = np.asarray(info["loaded"].model.predict(obs[:64], deterministic=True)[0])
    assert np.abs(export.onnx_actions(path, obs[:64]) - raw).max() > 1e-2


@pytest.mark.slow
def test_batch_first_any_batch_size(exported: tuple[Path, dict]) -> None:
    path, info = exported
    obs = export.episode_observations(info["loaded"], info["env_id"], info["env_kwargs"], 7)
    one_by_one = np.concatenate([export.onnx_actions(path, obs[i: i + 1]) for i in range(7)])
    np.testing.assert_allclose(export.onnx_actions(path, obs), one_by_one, rtol=0, atol=1e-6)


@pytest.mark.slow
def test_metadata_names_env_and_layouts(exported: tuple[Path, dict]) -> None:
    import onnx

    path, info = exported
    meta = {p.key: p.value for p in onnx.load(str(path)).metadata_props}
    assert meta["env_id"] == info["env_id"]
    assert json.loads(meta["env_kwargs"]) == info["env_kwargs"]
    layout = json.loads(meta["observation_layout"])
    assert sum(entry["length"] for entry in layout) == info["n_obs"]
    assert [a["input"] for a in json.loads(meta["action_layout"])][::4] == ["cone motor 1", "rotor motor 1"]
    assert meta["source_model"].startswith("model.zip sha256:")
    assert meta["source_statistics"].startswith("vecnormalize.pkl sha256:")


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=300)


@pytest.mark.slow
def test_cli_writes_the_file_and_checks_it(tmp_path: Path) -> None:
    out = tmp_path / "policy.onnx"
    result = run_cli("--model", "models/rotor_loss/model.zip", "--out", str(out), "--parity-observations", "200")
    assert result.returncode == 0, result.stderr
    assert out.is_file()
    assert "max |diff|" in result.stdout and "within" in result.stdout


@pytest.mark.parametrize(("args", "expected"), [
    (["--model", "missing/model.zip"], "missing/model.zip: no such policy file"),
    (["--model", "models/robust/model.zip", "--env", "QuadCone-v0"], "observation space has shape (70,)"),
    (["--model", "models/rotor_loss/model.zip", "--env-kwargs", "bogus=1"], "unexpected keyword argument 'bogus'"),
])
@pytest.mark.slow
def test_cli_errors_are_one_line(tmp_path: Path, args: list[str], expected: str) -> None:
    result = run_cli(*args, "--out", str(tmp_path / "x.onnx"))
    assert result.returncode == 2
    assert expected in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "x.onnx").exists()


@pytest.mark.slow
def test_cli_corrupt_model_is_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "model.zip"
    bad.write_bytes(b"not a zip")
    result = run_cli("--model", str(bad), "--out", str(tmp_path / "x.onnx"))
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0 and str(bad) in result.stderr


@pytest.mark.slow
def test_documented_motor_mapping_is_the_envs(exported: tuple[Path, dict]) -> None:
    """`export.motor_rates` with the file's ``action_scaling`` (what docs/onnx.md tells a firmware to do) gives
    the rates of the env's own mapping (which rounds the eq. 37 bound down to hold it exactly in floating point)
    for every fault flag pattern, up to that rounding."""
    import onnx
    from gymnasium import spec

    from quadcone_gym import _core, is_admissible

    path, info = exported
    scaling = json.loads({p.key: p.value for p in onnx.load(str(path)).metadata_props}["action_scaling"])
    core = _core.EnvCoreHandle(1, 1, 0, **{**spec(info["env_id"]).kwargs, **info["env_kwargs"]})
    rng = np.random.default_rng(1)
    for pattern in range(16):
        failed = np.array([(pattern >> k) & 1 for k in range(4)], dtype=bool)
        for a in rng.uniform(-1.3, 1.3, (25, 8)):
            envs = np.asarray(core.map_action(a, failed))
            np.testing.assert_allclose(export.motor_rates(a, failed, scaling), envs, rtol=1e-12, atol=1e-9)
            assert all(is_admissible(envs[k], envs[4 + k], bool(failed[k])) for k in range(4))


ROTOR_LOSS = str(ROOT / "models" / "rotor_loss" / "model.zip")


@pytest.mark.parametrize("opset", [15, 17, 18, "newest"])
@pytest.mark.slow
def test_opset_is_the_files(opset: int | str, tmp_path: Path) -> None:
    """--opset N writes opset N (checked in the file), from 15 to the installed onnx's newest."""
    import onnx

    n = onnx.defs.onnx_opset_version() if opset == "newest" else int(opset)
    out = tmp_path / "p.onnx"
    assert export.main(["--model", ROTOR_LOSS, "--out", str(out), "--opset", str(n), "--parity-observations",
                        "100"]) == 0
    assert [(o.domain, o.version) for o in onnx.load(str(out)).opset_import] == [("", n)]


@pytest.mark.parametrize("opset", [1, 7, 13, 14, 99])
def test_an_opset_the_exporter_does_not_write_is_refused_before_writing(opset: int, tmp_path: Path,
                                                                       capsys: pytest.CaptureFixture[str]) -> None:
    """The issue's case: --opset 1, 7, 13 and 99 exited 0 with an opset-18 file."""
    import onnx

    out = tmp_path / "p.onnx"
    with pytest.raises(SystemExit) as exit_info:
        export.main(["--model", ROTOR_LOSS, "--out", str(out), "--opset", str(opset)])
    assert exit_info.value.code == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert f"--opset: must be in 15..{onnx.defs.onnx_opset_version()}" in line and f"got {opset}" in line, line
    assert not out.exists()


@pytest.mark.parametrize("tolerance", ["nan", "-1", "inf"])
def test_a_bad_tolerance_is_refused_before_writing(tolerance: str, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """The issue's case: --tolerance nan or -1 wrote the file, then failed the parity check it cannot pass."""
    out = tmp_path / "p.onnx"
    with pytest.raises(SystemExit) as exit_info:
        export.main(["--model", ROTOR_LOSS, "--out", str(out), "--tolerance", tolerance])
    assert exit_info.value.code == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert f"--tolerance: must be >= 0, got {tolerance}" in line, line
    assert not out.exists()
