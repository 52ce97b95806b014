"""Every bad input to the command-line scripts (train.py, evaluate.py, export.py, record.py) is one usage-error
line: exit status 2 and exactly one line on stderr, naming the argument or file and what is allowed, no traceback.

Bad paths (missing, unwritable, a file where a directory belongs and the reverse), corrupt files (YAML, JSON,
policy archives, statistics that are not the policy's own), bad numbers (nan, negative, zero where not allowed)
and env keywords the Rust core refuses."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("stable_baselines3")

from test_artifacts import TINY_YAML  # 4 envs x 64 steps: a rollout of 256 steps

# Each case runs a script in a new Python process (train.py loads torch first); a short training run is shared.
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"


#: The options that make a train.py run small and keep its files in the test's folder.
TINY = ["--timesteps", "64", "--tensorboard-log", "", "--no-progress-bar", "--eval-freq", "0"]


@pytest.fixture(scope="module")
def interrupted_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished run of `TINY_YAML`, its record marked interrupted (as after Ctrl-C: resumable from model.zip)."""
    d = tmp_path_factory.mktemp("run")
    (d / "tiny.yml").write_text(TINY_YAML)
    out = d / "run"
    subprocess.run([sys.executable, str(ROOT / "train" / "train.py"), "--hyperparams", str(d / "tiny.yml"),
                    "--mode", "rotor_loss", "--out", str(out), "--run-dir", str(out), *TINY], cwd=d, check=True,
                   timeout=300, capture_output=True)
    record = json.loads((out / "training.json").read_text())
    record["status"] = "interrupted"
    (out / "training.json").write_text(json.dumps(record))
    return out


def tiny_yaml(tmp: Path, text: str = TINY_YAML, extra: str = "", name: str = "hp.yml") -> str:
    path = tmp / name
    path.write_text(text + extra)
    return str(path)


def a_file(tmp: Path, name: str = "a_file", content: bytes = b"x") -> Path:
    path = tmp / name
    path.write_bytes(content)
    return path


def copy_model(tmp: Path, model: str = "rotor_loss", stats_of: str | None = None, record: str | None = None) -> Path:
    """A copy of a committed model in ``tmp/m``: its statistics (or ``stats_of``'s) and, when given, a
    ``training.json`` with the content ``record``."""
    d = tmp / "m"
    d.mkdir()
    shutil.copy(MODELS / model / "model.zip", d / "model.zip")
    shutil.copy(MODELS / (stats_of or model) / "vecnormalize.pkl", d / "vecnormalize.pkl")
    if record is not None:
        (d / "training.json").write_text(record)
    return d / "model.zip"


def a_dir(tmp: Path, name: str) -> Path:
    path = tmp / name
    path.mkdir()
    return path


def statistics_not_a_pickle(tmp: Path) -> Path:
    path = copy_model(tmp)
    (path.parent / "vecnormalize.pkl").write_bytes(b"not a pickle")
    return path


def opsets() -> str:
    """The opsets export.py writes, as its error names them: 15 to the installed onnx's newest."""
    onnx = pytest.importorskip("onnx")
    return f"15..{onnx.defs.onnx_opset_version()}"


def truncated_model(tmp: Path) -> Path:
    path = copy_model(tmp)
    path.write_bytes(path.read_bytes()[:4000])
    return path


def resume_copy(run: Path, tmp: Path, *, drop: str | None = None, record: str | None = None) -> str:
    """A copy of the interrupted run, with the file ``drop`` deleted or its training.json replaced."""
    out = tmp / "run"
    shutil.copytree(run, out)
    if drop is not None:
        (out / drop).unlink()
    if record is not None:
        (out / "training.json").write_text(record)
    return str(out)


Args = list[str] | Callable[[Path, Path], list[str]]


def case(script: str, name: str, args: Args, *named: str) -> Any:
    """A bad input: ``args`` (or a function of the test's folder and the interrupted run making them) and the
    words that the error line must contain."""
    return pytest.param(script, args, named, id=f"{script.removesuffix('.py')}-{name}")


CASES = [
    # train.py: the bad inputs of issue 23, item 14.
    case("train.py", "yaml-entry-not-a-mapping", lambda t, r: ["--hyperparams", tiny_yaml(t, "QuadCone-v0: 5\n")],
         "--hyperparams", "hp.yml", "mapping"),
    case("train.py", "yaml-unknown-ppo-key", lambda t, r: ["--hyperparams", tiny_yaml(t, extra="  bogus_key: 1\n")],
         "--hyperparams", "bogus_key"),
    case("train.py", "yaml-bad-schedule",
         lambda t, r: ["--hyperparams", tiny_yaml(t, extra="  learning_rate: lin_abc\n")],
         "--hyperparams", "learning_rate", "lin_abc"),
    case("train.py", "yaml-batch-size-0",
         lambda t, r: ["--hyperparams", tiny_yaml(t, TINY_YAML.replace("batch_size: 64", "batch_size: 0"))],
         "--hyperparams", "batch_size", ">= 2"),
    case("train.py", "env-kwargs-bad-yaml", ["--env-kwargs", "gusts=[1"], "--env-kwargs", "gusts=[1"),
    case("train.py", "env-kwargs-refused-by-the-core", ["--env-kwargs", "gusts=99"], "--env-kwargs", "gusts"),
    case("train.py", "out-unwritable", ["--out", "/proc/x"], "--out", "/proc/x"),
    case("train.py", "out-is-a-file", lambda t, r: ["--out", str(a_file(t))], "--out", "a_file", "not a directory"),
    case("train.py", "out-under-a-file", lambda t, r: ["--out", str(a_file(t) / "sub")], "--out", "a_file/sub"),
    case("train.py", "resume-corrupt-record", lambda t, r: ["--resume", resume_copy(r, t, record="{not json")],
         "--resume", "run/training.json"),
    case("train.py", "resume-model-deleted", lambda t, r: ["--resume", resume_copy(r, t, drop="model.zip")],
         "--resume", "run/model.zip: no such policy file"),
    # train.py: more of the same kinds.
    case("train.py", "yaml-syntax", lambda t, r: ["--hyperparams", tiny_yaml(t, "QuadCone-v0:\n  n_envs: [4\n")],
         "--hyperparams", "hp.yml", "line"),
    case("train.py", "run-dir-unwritable", ["--run-dir", "/proc/x"], "--run-dir", "/proc/x"),
    case("train.py", "init-model-corrupt-record", lambda t, r: ["--init-model", str(copy_model(t, record="{"))],
         "--init-model", "m/training.json"),
    # evaluate.py
    case("evaluate.py", "out-unwritable", ["--out", "/proc/x"], "--out", "/proc/x"),
    case("evaluate.py", "out-is-a-file", lambda t, r: ["--out", str(a_file(t))], "--out", "a_file"),
    case("evaluate.py", "report-unwritable", ["--report", "/proc/x/report.md"], "--report", "/proc/x"),
    case("evaluate.py", "template-missing",
         lambda t, r: ["--report", str(t / "r.md"), "--template", str(t / "none.md")], "--template", "none.md"),
    case("evaluate.py", "model-missing", lambda t, r: ["--model", f"rotor_loss={t / 'none.zip'}"],
         "--model", "none.zip"),
    case("evaluate.py", "model-truncated", lambda t, r: ["--model", f"rotor_loss={truncated_model(t)}"],
         "m/model.zip"),
    case("evaluate.py", "statistics-not-a-pickle",
         lambda t, r: ["--model", f"rotor_loss={statistics_not_a_pickle(t)}"], "m/vecnormalize.pkl"),
    case("evaluate.py", "foreign-statistics",
         lambda t, r: ["--model", f"rotor_loss={copy_model(t, stats_of='healthy')}"],
         "m/vecnormalize.pkl", "not the statistics"),
    case("evaluate.py", "corrupt-record", lambda t, r: ["--model", f"rotor_loss={copy_model(t, record='{')}"],
         "m/training.json"),
    case("evaluate.py", "episodes-nan", ["--episodes", "nan"], "--episodes", "nan"),
    case("evaluate.py", "suite-first-seed-negative", ["--suite", "--first-seed", "-1"], "--first-seed", "-1"),
    case("evaluate.py", "suite-model-missing",
         lambda t, r: ["--suite", "--controllers", "robust", "--model", f"robust={t / 'none.zip'}"],
         "--model", "none.zip"),
    # export.py (--opset: issue 23, item 5; --tolerance: item 13)
    *(case("export.py", f"opset-{n}", ["--opset", n], "--opset", n, "OPSETS") for n in ("1", "7", "13", "99")),
    case("export.py", "tolerance-nan", ["--tolerance", "nan"], "--tolerance", "nan", ">= 0"),
    case("export.py", "tolerance-negative", ["--tolerance", "-1"], "--tolerance", "-1", ">= 0"),
    case("export.py", "parity-observations-negative", ["--parity-observations", "-1"], "--parity-observations"),
    case("export.py", "out-unwritable", ["--out", "/proc/x/y.onnx"], "--out", "/proc/x"),
    case("export.py", "out-is-a-directory", lambda t, r: ["--out", str(a_dir(t, "d.onnx"))],
         "--out", "d.onnx", "directory"),
    case("export.py", "model-missing", lambda t, r: ["--model", str(t / "none.zip")], "--model", "none.zip"),
    case("export.py", "model-truncated", lambda t, r: ["--model", str(truncated_model(t))], "m/model.zip"),
    case("export.py", "corrupt-record", lambda t, r: ["--model", str(copy_model(t, record="{"))],
         "--model", "m/training.json"),
    case("export.py", "env-kwargs-refused-by-the-core", ["--env-kwargs", "gusts=99"], "--env-kwargs", "gusts"),
    case("export.py", "env-kwargs-bad-yaml", ["--env-kwargs", "gusts=[1"], "--env-kwargs", "gusts=[1"),
    # record.py
    case("record.py", "out-unwritable", ["--out", "/proc/x/y.gif"], "--out", "/proc/x"),
    case("record.py", "seed-negative", ["--seed", "-1"], "--seed", "-1", ">= 0"),
    case("record.py", "fps-nan", ["--fps", "nan"], "--fps", "nan"),
    case("record.py", "seconds-nan", ["--seconds", "nan"], "--seconds", "nan", "> 0"),
    case("record.py", "seconds-negative", ["--seconds", "-1"], "--seconds", "-1", "> 0"),
    case("record.py", "model-missing", lambda t, r: ["--model", str(t / "none.zip")], "--model", "none.zip"),
    case("record.py", "model-truncated", lambda t, r: ["--model", str(truncated_model(t))], "m/model.zip"),
    case("record.py", "corrupt-record", lambda t, r: ["--model", str(copy_model(t, record="{"))],
         "--model", "m/training.json"),
    case("record.py", "env-kwargs-refused-by-the-core", ["--env-kwargs", "gusts=99"], "--env-kwargs", "gusts"),
    case("record.py", "env-kwargs-bad-yaml", ["--env-kwargs", "gusts=[1"], "--env-kwargs", "gusts=[1"),
]


def base_arguments(script: str, tmp: Path) -> list[str]:
    """What each script needs besides a case's arguments (a case's own option comes later and wins)."""
    rotor_loss = str(MODELS / "rotor_loss" / "model.zip")
    return {
        "train.py": ["--mode", "rotor_loss", "--hyperparams", tiny_yaml(tmp, name="base.yml"), "--out",
                     str(tmp / "o"), "--run-dir", str(tmp / "o"), *TINY],
        "evaluate.py": ["--modes", "rotor_loss", "--controllers", "ppo", "--episodes", "1", "--plot-episodes", "0",
                        "--out", str(tmp / "e")],
        "export.py": ["--model", rotor_loss, "--out", str(tmp / "p.onnx"), "--parity-observations", "10"],
        "record.py": ["--model", rotor_loss, "--out", str(tmp / "v.gif"), "--seconds", "0.1", "--size", "64"],
    }[script]


@pytest.mark.parametrize(("script", "args", "named"), CASES)
def test_bad_input_is_one_line_naming_it(script: str, args: Args, named: tuple[str, ...], tmp_path: Path,
                                         interrupted_run: Path) -> None:
    work = tmp_path / "work"
    work.mkdir()
    if callable(args):
        args = args(work, interrupted_run)
    base = [] if "--resume" in args else base_arguments(script, work)  # a resumed run takes its own settings
    out = subprocess.run([sys.executable, str(ROOT / "train" / script), *base, *args], cwd=work,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 2, out.stderr
    lines = out.stderr.splitlines()
    assert len(lines) == 1 and "Traceback" not in out.stderr, out.stderr
    assert lines[0].startswith(f"{script}: error: "), out.stderr
    for word in named:
        word = opsets() if word == "OPSETS" else word
        assert word in lines[0], f"{word!r} not in {lines[0]!r}"
    assert "model.zip.zip" not in lines[0]
