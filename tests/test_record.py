"""Episode videos (train/record.py, quadcone_gym.evaluation.video): frames of the env's rendering with the
overlay, written as GIF and MP4."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("pygame")
pytest.importorskip("moviepy")
from quadcone_gym.evaluation import open_loop_policy
from quadcone_gym.evaluation import video as record

iio = pytest.importorskip("imageio.v3")

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "train" / "record.py"


def test_overlay_names_time_distance_and_failed_mask() -> None:
    before = record.overlay_lines({"time": 1.5, "distance": 0.02, "failed_mask": [False] * 4}, "title")
    after = record.overlay_lines({"time": 3.25, "distance": 0.123, "failed_mask": [True, False, True, False]}, "t")
    assert before[1][0] == "t =  1.50 s   distance = 0.020 m"
    assert before[2] == ("rotor motors: all working", record.HEALTHY)
    assert after[2] == ("rotor motors failed: 1 3", record.FAILED)


def test_overlay_is_drawn_on_the_frame() -> None:
    env = gym.make("QuadCone-v0", mode="rotor_loss", render_mode="rgb_array", render_size=(200, 200))
    env.reset(seed=1000)
    frame = env.render()
    env.close()
    annotated = record.annotate(frame, [("rotor motors failed: 1 2 3 4", record.FAILED)])
    assert annotated.shape == frame.shape and annotated.dtype == np.uint8
    changed = np.any(annotated != frame, axis=2)
    assert changed[:30, :].sum() > 50  # the text, at the top
    assert not changed[40:, :].any()  # and nothing else
    reds = (annotated[..., 0] > 150) & (annotated[..., 1] < 100)
    assert reds[:30].any()


def test_mid_flight_fault_shows_in_the_frames() -> None:
    """An episode through a mid-flight loss at 0.25 s: a frame every 100/fps steps, its status line red from the
    first frame after the fault."""
    env = gym.make("QuadCone-v0", mode="fault_injection", render_mode="rgb_array", render_size=(160, 160),
                   fault_window=(0.25, 0.25))
    frames, summary = record.record(env, open_loop_policy, 1000, fps=10, title="x", seconds=0.5)
    env.close()
    assert summary["steps"] == 50 and summary["ended"] == "stopped" and not summary["success"]
    assert len(frames) == len(summary["captions"]) == 1 + 5
    assert [c[1][0][:8] for c in summary["captions"]] == [f"t = {t:5.2f}"[:8] for t in (0, 0.1, 0.2, 0.3, 0.4, 0.5)]
    status = [c[2] for c in summary["captions"]]
    assert status == [("rotor motors: all working", record.HEALTHY)] * 3 + \
        [("rotor motors failed: 1 2 3 4", record.FAILED)] * 3


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
@pytest.mark.parametrize(("n", "fps"), [(10, 10), (9, 7), (26, 25), (1, 25)])
def test_write_keeps_every_frame(tmp_path: Path, suffix: str, n: int, fps: int) -> None:
    frames = [np.full((32, 32, 3), 5 + 9 * k, np.uint8) for k in range(n)]
    out = tmp_path / f"frames{suffix}"
    record.write(frames, out, fps)
    read = iio.imread(out, index=None)
    assert len(read) == n
    # each frame in its place (the MP4's lossy coding within a few levels)
    np.testing.assert_allclose(read[..., :3].reshape(n, -1).mean(axis=1), [5 + 9 * k for k in range(n)], atol=3)


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
@pytest.mark.slow
def test_cli_writes_a_readable_video(tmp_path: Path, suffix: str) -> None:
    out = tmp_path / f"episode{suffix}"
    result = subprocess.run([sys.executable, str(SCRIPT), "--model", "models/rotor_loss/model.zip", "--out", str(out),
                             "--seconds", "1", "--fps", "10", "--size", "128"], capture_output=True, text=True,
                            cwd=ROOT, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "stopped" in result.stdout
    frames = iio.imread(out, index=None)
    assert frames.shape[1:3] == (128, 128) and len(frames) >= 5
    assert not list(tmp_path.glob(".*tmp*"))  # the temporary file was renamed into place


@pytest.mark.parametrize(("args", "expected"), [
    (["--model", "missing/model.zip", "--out", "x.gif"], "missing/model.zip: no such policy file"),
    (["--out", "x.avi"], "expected a file ending in .mp4 or .gif"),
    (["--out", "x.gif", "--fps", "0"], "--fps: must be in 1..100"),
    (["--out", "x.gif", "--pattern", "none", "--env-kwargs", "gust_max=-1"], "gust_max = -1 is invalid"),
    (["--out", "x.gif", "--model", str(ROOT / "models/robust/model.zip"), "--env", "QuadCone-v0"],
     "observation space has shape (70,)"),
])
@pytest.mark.slow
def test_cli_errors_are_one_line(tmp_path: Path, args: list[str], expected: str) -> None:
    result = subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, cwd=tmp_path,
                            timeout=300, )
    assert result.returncode == 2, result.stderr
    assert expected in result.stderr and "Traceback" not in result.stderr
    assert not list(tmp_path.iterdir())
