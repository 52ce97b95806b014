"""Drawing of the quad-cone-rotor with pygame (the library Gymnasium's own environments render with).

The camera looks at the target from a fixed direction; the world frame has Z up. Drawn: the target
(green cross and ring), the body and its arms (arm 1 red), each cone axis (blue), each rotor disc
(grey) and thrust vector (orange, length proportional to the thrust; a quarter of the hover weight
per rotor is 0.1 m), and the ground shadow. With ``pad`` (the landing task) the camera looks at a point
over the pad from farther away, and the ground z = 0 is drawn with the pad (green ring of the pad's radius)
in place of the target.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Renderer", "annotate"]


def _pygame() -> Any:
    try:
        import pygame
    except ImportError as exc:  # pragma: no cover - depends on the installation
        from gymnasium.error import DependencyNotInstalled

        raise DependencyNotInstalled(
            'pygame is not installed; run `pip install "quadcone-gym[render]"` to render'
        ) from exc
    return pygame


class Renderer:
    """Projects the vehicle's world-frame geometry to an RGB image."""

    def __init__(self, target: NDArray[np.float64], weight_per_rotor: float, width: int = 480,
                 height: int = 480, scale: float = 500.0, pad: tuple[float, float, float] | None = None,
                 span: float | None = None) -> None:
        """``pad``: (x, y, radius) of the landing task's pad on the ground z = 0 [m]; the camera then looks at
        1.5 m over it and shows about 4 m. ``span``: the width shown [m] (the tracking task's 3 m), in place
        of ``scale``."""
        self.pg = _pygame()
        self.pad = pad
        if pad is not None:
            target = np.array([pad[0], pad[1], 1.5])
            scale = min(width, height) / 4.0
        elif span is not None:
            scale = min(width, height) / span
        self.width, self.height, self.scale = width, height, scale
        self.target = np.asarray(target, dtype=np.float64)
        self.weight_per_rotor = weight_per_rotor
        az, el = np.deg2rad(-55.0), np.deg2rad(20.0)
        forward = -np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        self.view = np.stack([right, up])
        self.surface = self.pg.Surface((width, height))
        self.window: Any = None
        self.clock: Any = None

    def project(self, p: NDArray[np.float64]) -> tuple[int, int]:
        x, y = self.view @ (np.asarray(p) - self.target)
        return int(round(self.width / 2 + self.scale * x)), int(round(self.height / 2 - self.scale * y))

    def _line(self, color: tuple[int, int, int], a: NDArray[np.float64], b: NDArray[np.float64],
              width: int = 2) -> None:
        self.pg.draw.line(self.surface, color, self.project(a), self.project(b), width)

    def draw(self, geometry: dict[str, Any], rotor_failed: bool,
             goal: NDArray[np.float64] | None = None) -> NDArray[np.uint8]:
        """The frame; ``goal`` (the tracking task's r(t)) is drawn as the target's cross and ring where it is."""
        pg = self.pg
        s = self.surface
        s.fill((250, 250, 247) if not rotor_failed else (253, 240, 236))
        ground = self.target[2] - 0.5 if self.pad is None else 0.0
        half = 0.5 if self.pad is None else 1.0
        # Ground grid.
        for k in np.linspace(-half, half, 6):
            c = (215, 215, 210)
            self._line(c, self.target + [k, -half, ground - self.target[2]],
                       self.target + [k, half, ground - self.target[2]], 1)
            self._line(c, self.target + [-half, k, ground - self.target[2]],
                       self.target + [half, k, ground - self.target[2]], 1)
        t = self.target if goal is None else np.asarray(goal, dtype=np.float64)
        if self.pad is None:  # the target
            for axis in np.eye(3):
                self._line((40, 160, 60), t - 0.04 * axis, t + 0.04 * axis, 2)
            pg.draw.circle(s, (40, 160, 60), self.project(t), 10, 1)
        else:  # the pad
            x, y, r = self.pad
            ring = [self.project(np.array([x + r * np.cos(a), y + r * np.sin(a), 0.0]))
                    for a in np.linspace(0.0, 2 * np.pi, 32, endpoint=False)]
            pg.draw.polygon(s, (40, 160, 60), ring, 2)
        pos = np.asarray(geometry["position"])
        tips = pos + np.asarray(geometry["arm_tips"])
        # Shadow.
        shadow = [self.project(np.array([p[0], p[1], ground])) for p in tips]
        pg.draw.polygon(s, (205, 205, 200), shadow)
        # Body and arms.
        for k, tip in enumerate(tips):
            self._line((200, 40, 40) if k == 0 else (60, 60, 70), pos, tip, 4)
        pg.draw.circle(s, (60, 60, 70), self.project(pos), 6)
        cone_axes = np.asarray(geometry["cone_axes"])
        rotor_axes = np.asarray(geometry["rotor_axes"])
        thrusts = np.asarray(geometry["thrusts"])
        for k, tip in enumerate(tips):
            self._line((50, 90, 210), tip, tip + 0.05 * cone_axes[k], 2)
            z = rotor_axes[k]
            e1 = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(z, e1)
            ang = np.linspace(0.0, 2 * np.pi, 20, endpoint=False)
            disc = [self.project(tip + 0.05 * z + 0.055 * (np.cos(a) * e1 + np.sin(a) * e2)) for a in ang]
            pg.draw.polygon(s, (150, 150, 160), disc, 1)
            length = 0.1 * thrusts[k] / self.weight_per_rotor
            self._line((240, 140, 20), tip + 0.05 * z, tip + 0.05 * z + length * z, 3)
        return np.transpose(np.array(pg.surfarray.pixels3d(s), dtype=np.uint8), (1, 0, 2)).copy()

    def show(self, frame_surface_fps: int) -> None:
        """Shows the last drawn frame in a window (the ``human`` render mode)."""
        pg = self.pg
        if self.window is None:
            if not any(os.environ.get(k) for k in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")):
                # No screen: SDL's dummy driver. (Its "offscreen" fallback loads EGL libraries that clash
                # with other native extensions loaded later in the process, such as torch's triton.)
                os.environ["SDL_VIDEODRIVER"] = "dummy"
            pg.display.init()
            self.window = pg.display.set_mode((self.width, self.height))
            pg.display.set_caption("quadcone-gym")
            self.clock = pg.time.Clock()
        self.window.blit(self.surface, (0, 0))
        pg.event.pump()
        pg.display.flip()
        self.clock.tick(frame_surface_fps)

    def close(self) -> None:
        if self.window is not None:
            self.pg.display.quit()
            self.window = None


def annotate(frame: NDArray[np.uint8], lines: list[tuple[str, tuple[int, int, int]]],
             size: int | None = None) -> NDArray[np.uint8]:
    """``frame`` (H, W, 3) with text lines drawn at its top left, each ``(text, rgb)``, in pygame's default
    font at ``size`` px (default: 1/22 of the height)."""
    pg = _pygame()
    if not pg.font.get_init():
        pg.font.init()
    height = frame.shape[0]
    font = pg.font.Font(None, size or max(12, height // 22))
    surface = pg.surfarray.make_surface(np.ascontiguousarray(np.transpose(frame, (1, 0, 2))))
    y = 6
    for text, color in lines:
        image = font.render(text, True, color)
        surface.blit(image, (8, y))
        y += image.get_height() + 2
    return np.transpose(np.array(pg.surfarray.pixels3d(surface), dtype=np.uint8), (1, 0, 2)).copy()
