"""Headless frame drawing with Pillow, and a lazily imported matplotlib viewer.

``Canvas`` maps a world rectangle ``xlim x ylim`` affinely onto a ``width x height`` image
(y pointing up in the world, down in the image) and draws boxes, polygons and polylines in
world coordinates. ``HumanViewer`` shows frames in a matplotlib window; matplotlib is imported
only when the first frame is shown, so importing ``envs`` never needs a display.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

Color = tuple[int, int, int]


class Canvas:
    """An RGB image with world-coordinate drawing: pixel = (x - x0) * sx, (y1 - y) * sy."""

    def __init__(
        self,
        width: int,
        height: int,
        xlim: tuple[float, float],
        ylim: tuple[float, float],
        background: Color = (255, 255, 255),
    ) -> None:
        self.width, self.height = int(width), int(height)
        self._x0, self._y1 = float(xlim[0]), float(ylim[1])
        self._sx = self.width / (float(xlim[1]) - float(xlim[0]))
        self._sy = self.height / (float(ylim[1]) - float(ylim[0]))
        self.image = Image.new("RGB", (self.width, self.height), background)
        self.draw = ImageDraw.Draw(self.image)

    def to_pixels(self, points: np.ndarray) -> list[tuple[float, float]]:
        """Map ``(K, 2)`` world points to a list of pixel coordinates."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        u = (pts[:, 0] - self._x0) * self._sx
        v = (self._y1 - pts[:, 1]) * self._sy
        return list(zip(u.tolist(), v.tolist(), strict=True))

    def box(self, xr: Sequence[float] | np.ndarray, yr: Sequence[float] | np.ndarray,
            fill: Color | None, outline: Color | None = None) -> None:
        """Draw the axis-aligned box ``xr x yr``."""
        (u0, v0), (u1, v1) = self.to_pixels(np.array([[xr[0], yr[1]], [xr[1], yr[0]]]))
        self.draw.rectangle((u0, v0, u1, v1), fill=fill, outline=outline)

    def polygon(self, points: np.ndarray, fill: Color, outline: Color | None = None) -> None:
        """Draw a filled polygon through the ``(K, 2)`` world points."""
        self.draw.polygon(self.to_pixels(points), fill=fill, outline=outline)

    def polyline(self, points: np.ndarray, fill: Color, width: int = 1) -> None:
        """Draw a polyline through the ``(K, 2)`` world points (nothing for fewer than 2)."""
        pix = self.to_pixels(points)
        if len(pix) >= 2:
            self.draw.line(pix, fill=fill, width=width)

    def to_array(self) -> np.ndarray:
        """Return the frame as a fresh ``(height, width, 3)`` uint8 array."""
        return np.array(self.image, dtype=np.uint8)


class HumanViewer:
    """Shows frames in a matplotlib window, created on the first frame.

    Uses ``canvas.draw_idle`` and ``flush_events`` rather than ``plt.pause``, so on a
    non-interactive (headless) backend showing a frame is a silent no-op.
    """

    def __init__(self, title: str) -> None:
        self._title = title
        self._fig: Any = None
        self._im: Any = None

    def show(self, frame: np.ndarray) -> None:
        """Display ``frame`` (an ``(H, W, 3)`` uint8 array)."""
        import matplotlib.pyplot as plt

        if self._fig is None or not plt.fignum_exists(self._fig.number):
            plt.ion()
            self._fig, ax = plt.subplots()
            ax.set_axis_off()
            ax.set_title(self._title)
            self._im = ax.imshow(frame)
        else:
            self._im.set_data(frame)
        self._fig.canvas.draw_idle()
        self._fig.canvas.flush_events()

    def close(self) -> None:
        """Close the window if one was opened."""
        if self._fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
            self._fig = None
            self._im = None


class FrameRendering:
    """`render` and `close` for an environment that draws its frames with `_draw_frame()`:
    ``rgb_array`` returns the frame, ``human`` shows it in a `HumanViewer` titled `render_title`.
    Put it before `gymnasium.Env` in the bases."""

    render_mode: str | None
    render_title: str = "redax"
    _viewer: HumanViewer | None = None

    def _draw_frame(self) -> np.ndarray:  # pragma: no cover - provided by the environment
        raise NotImplementedError

    def render(self) -> np.ndarray | None:
        """``rgb_array``: an ``(H, W, 3)`` uint8 frame; ``human``: show it in a window."""
        if self.render_mode is None:
            return None
        frame = self._draw_frame()
        if self.render_mode == "rgb_array":
            return frame
        if self._viewer is None:
            self._viewer = HumanViewer(self.render_title)
        self._viewer.show(frame)
        return None

    def close(self) -> None:
        """Close the human viewer, if any."""
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
