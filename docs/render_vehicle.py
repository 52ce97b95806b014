"""Renders the README's picture of the vehicle: `python docs/render_vehicle.py` writes docs/vehicle.png.

Left: healthy hover (θ = (0, π, 0, π), eq. 28-29). Right: after the loss of all four rotor motors, hovering
on the cone motors alone (eq. 30-33), 0.5 s in.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

import quadcone_gym  # noqa: F401  (registers QuadCone-v0)


def frame(mode: str, steps: int) -> np.ndarray:
    env = gym.make("QuadCone-v0", mode=mode, render_mode="rgb_array", render_size=(360, 360))
    env.reset(seed=0, options={"perturb": False})
    for _ in range(steps):
        env.step(env.unwrapped.open_loop_action())  # type: ignore[attr-defined]
    image = env.render()
    env.close()
    assert isinstance(image, np.ndarray)
    return image


def main() -> None:
    from PIL import Image

    image = np.concatenate([frame("healthy", 20), frame("rotor_loss", 50)], axis=1)
    out = Path(__file__).with_name("vehicle.png")
    Image.fromarray(image).save(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
