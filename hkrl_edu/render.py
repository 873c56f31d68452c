"""Drawing: the pendulum's frames and animations, captions, and the package's one GIF writer.

* :func:`save_gif` writes a list of RGB frames as a looping GIF (PIL), optionally on one shared
  palette of a few colours (small files) and with a comment (the GIF's title).  Every GIF of the
  package goes through it: the pendulum's here, the hexapod's (:func:`hkrl_edu.hexapod.video`).
* :func:`caption` writes lines of text on a frame (the hexapod's frames come from PyBullet).
* :class:`PendulumPicture` draws one pendulum state on a matplotlib Agg canvas (no pyplot, no
  global state) and returns the RGB image: ``PendulumSwingUp.render()`` uses it.
* :func:`animate_pendulum` turns a trajectory into a GIF (``hkrl_edu.pendulum.video``).

matplotlib and PIL are imported when something is drawn, not on import.  The paper's figures are
in :mod:`hkrl_edu.plotting`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hkrl_edu._validate import as_finite, check_int, check_positive, check_range

__all__ = ["save_gif", "caption", "PendulumPicture", "animate_pendulum"]

#: Frames sampled (evenly) to build the shared palette of :func:`save_gif`.
PALETTE_SAMPLES = 16


def save_gif(frames: Sequence[np.ndarray], path: str | os.PathLike, fps: float = 25.0, *,
             colours: int | None = None, comment: str | None = None) -> Path:
    """Write ``frames`` ((H, W, 3) uint8 images) as a looping GIF at ``fps``; return the path.

    Parameters
    ----------
    frames : sequence of array (H, W, 3) or (H, W, 4), uint8
        The images, at least one (the alpha channel of RGBA images is dropped).
    path : str or Path
        The file to write (its folder is made if missing).
    fps : float
        Frames per second, in (0, 100]; each frame lasts ``round(1000 / fps)`` ms.
    colours : int, optional
        Quantise every frame to one shared palette of this many colours, in [2, 256] (median cut
        over up to :data:`PALETTE_SAMPLES` evenly spaced frames, no dithering): a few dozen colours
        keep a rendered scene legible and the file small, since unchanged regions then compress
        from frame to frame.  None (default): PIL's own palette per frame.
    comment : str, optional
        Stored as the GIF's comment (``PIL.Image.open(path).info["comment"]``): what the file shows.

    Notes
    -----
    PIL merges a frame identical to the one before it into that one (adding its duration), so
    a GIF of a still scene can hold fewer frames than were given; its running time is unchanged.
    """
    from PIL import Image

    fps = check_range("fps", fps, 0.0, 100.0, lo_open=True)
    if len(frames) == 0:
        raise ValueError("frames must contain at least one image, got 0")
    rgb = [np.asarray(f, dtype=np.uint8)[..., :3] for f in frames]
    if colours is None:
        images = [Image.fromarray(f) for f in rgb]
    else:
        colours = check_int("colours", colours, 2, 256)
        if len({f.shape for f in rgb}) != 1:
            raise ValueError(f"frames must all have one shape to share a palette, got "
                             f"{sorted({f.shape for f in rgb})}")
        sample = rgb[:: max(1, len(rgb) // PALETTE_SAMPLES)]
        palette = Image.fromarray(np.concatenate(sample, axis=0)).quantize(
            colours, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
        images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE)
                  for f in rgb]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    extra = {} if comment is None else {"comment": comment.encode()}
    images[0].save(path, save_all=True, append_images=images[1:],
                   duration=round(1000.0 / fps), loop=0, optimize=colours is not None, **extra)
    return path


def caption(frame: np.ndarray, lines: Sequence[str], *, size: int | None = None) -> np.ndarray:
    """``frame`` ((H, W, 3) uint8) with ``lines`` of dark text on a light band at its top left.

    ``size`` is the font size in pixels (default ``max(8, H // 20)``: 12 px on a 240-px frame).
    Returns a new array; ``frame`` is not changed.
    """
    from PIL import Image, ImageDraw, ImageFont

    img = Image.fromarray(np.asarray(frame, dtype=np.uint8)[..., :3])
    size = check_int("size", size if size is not None else max(8, img.height // 20), lo=4)
    font = ImageFont.load_default(size)
    text = "\n".join(lines)
    draw = ImageDraw.Draw(img, "RGBA")
    left, top, right, bottom = draw.multiline_textbbox((4, 3), text, font=font, spacing=2)
    draw.rectangle((0, 0, right + 4, bottom + 4), fill=(255, 255, 255, 190))
    draw.multiline_text((4, 3), text, fill=(20, 20, 20), font=font, spacing=2)
    return np.asarray(img).copy()


class PendulumPicture:
    """A pendulum of length ``l`` drawn on a square Agg canvas, redrawn state by state.

    The rod points from the pivot to the tip at angle ``theta`` (0 upright, counter-clockwise
    positive); a bar shows the command ``u`` (drawn in the direction the torque pushes the tip), and
    the text the time and ``u``.

    Parameters
    ----------
    l : float
        Rod length, > 0 (the axes span +-1.25 l).
    up_angle : float, optional
        Half-width of the "up" sector, drawn as two grey rays (the task's ``UP_ANGLE``); None: none.
    size_px : int
        Width and height of the drawing in pixels.
    title : str, optional
        What the picture shows, one or more lines (``\\n``), written in a band above the drawing
        (which makes the image taller by the band), in a font small enough to fit the width.
    """

    def __init__(self, l: float = 1.0, *, up_angle: float | None = None, size_px: int = 500,
                 title: str | None = None):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle

        self.l = check_positive("l", l)
        size_px = check_int("size_px", size_px, lo=16)
        band = 0 if not title else 15 * (title.count("\n") + 1) + 6  # px of the title band
        fig = Figure(figsize=(size_px / 100, (size_px + band) / 100), dpi=100)
        FigureCanvasAgg(fig)
        ax = fig.add_axes((0, 0, 1, size_px / (size_px + band)))
        r = 1.25 * l
        ax.set_xlim(-r, r)
        ax.set_ylim(-r, r)
        ax.set_aspect("equal")
        ax.axis("off")
        ax.add_patch(Circle((0, 0), l, fill=False, ls=":", color="0.8"))
        if up_angle is not None:  # the "up" sector |theta| < up_angle
            for side in (-1.0, 1.0):
                ax.plot([0, side * l * np.sin(up_angle)], [0, l * np.cos(up_angle)], color="0.85",
                        lw=1)
        (self._rod,) = ax.plot([], [], color="tab:blue", lw=6, solid_capstyle="round")
        (self._bob,) = ax.plot([], [], "o", color="tab:red", ms=18)
        ax.plot([0], [0], "ko", ms=6)
        self._text = ax.text(-r * 0.95, r * 0.95, "", fontsize=12, family="monospace", va="top")
        self._torque = ax.barh([-r * 0.9], [0.0], height=0.08 * l, color="tab:orange")[0]
        if title:
            text = fig.text(0.02, 1 - 3 / (size_px + band), title, ha="left", va="top",
                            fontsize=9, linespacing=1.25)
            fig.canvas.draw()
            width = text.get_window_extent().width
            if width > 0.96 * size_px:  # shrink the font to fit the width
                text.set_fontsize(9 * 0.96 * size_px / width)
        self.figure = fig

    def draw(self, theta: float, u: float = 0.0, t: float = 0.0) -> np.ndarray:
        """The picture of the state ``theta`` under command ``u`` at time ``t``: (H, W, 3) uint8."""
        theta, u, t, l = float(theta), float(u), float(t), self.l
        # tip position with theta = 0 upright, counter-clockwise positive
        x, y = -l * np.sin(theta), l * np.cos(theta)
        self._rod.set_data([0, x], [0, y])
        self._bob.set_data([x], [y])
        self._text.set_text(f"t = {t:5.2f} s\nu = {u:+.2f}")
        self._torque.set_width(-u * l)  # drawn in the direction the torque pushes the tip
        self.figure.canvas.draw()
        return np.array(self.figure.canvas.buffer_rgba())[..., :3].copy()


def animate_pendulum(trajectory_thetas, dt: float, path, *, fps: int = 25, l: float = 1.0,
                     up_angle: float | None = None, commands=None,
                     title: str | None = None, colours: int | None = None) -> Path:
    """Save a pendulum trajectory as an animated GIF (:class:`PendulumPicture`, :func:`save_gif`).

    Parameters
    ----------
    trajectory_thetas : array_like (T,)
        Angles theta (0 upright) sampled every ``dt`` seconds; wrapped or not.
    dt : float
        Sampling interval of the trajectory in s, > 0.
    path : str or Path
        Output file (``.gif``).
    fps : int
        Frames per second of the GIF, >= 1.  Every ``round(1 / (fps dt))``-th sample becomes a
        frame, so the GIF plays in real time (at ``1 / (stride dt)`` frames/s).
    l : float
        Drawn rod length.
    up_angle : float, optional
        Half-width of the "up" sector to draw (see :class:`PendulumPicture`).
    commands : array_like (T,), optional
        Normalised commands to show as a bar and a number.
    title : str, optional
        Written in the top right corner of every frame (what the animation shows) and stored as
        the GIF's comment.
    colours : int, optional
        Palette size (see :func:`save_gif`); None: PIL's own palette per frame.

    Returns
    -------
    pathlib.Path
        The written file.
    """
    th = as_finite("trajectory_thetas", trajectory_thetas).reshape(-1)
    if th.size == 0:
        raise ValueError("trajectory_thetas must contain at least one angle")
    dt = check_positive("dt", dt)
    fps = check_int("fps", fps, lo=1)
    us = np.zeros_like(th) if commands is None else as_finite("commands", commands).reshape(-1)
    if us.shape != th.shape:
        raise ValueError(f"commands must have shape {th.shape}, got {us.shape}")
    stride = max(1, round(1.0 / (fps * dt)))
    picture = PendulumPicture(l, up_angle=up_angle, size_px=300, title=title)
    frames = [picture.draw(th[i], us[i], i * dt) for i in range(0, th.size, stride)]
    return save_gif(frames, path, fps=max(1, round(1.0 / (stride * dt))), colours=colours,
                    comment=title)
