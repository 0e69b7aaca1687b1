"""Animations and stills of a run: the hexapod in 3-D, its centre's path and the update events.

matplotlib (3-D axes on an Agg canvas, never ``pyplot``) and pillow; no external binary for
GIF. MP4 goes through matplotlib's ``FFMpegWriter`` and needs ``ffmpeg`` on ``PATH``. One
figure is built once and its artists updated frame by frame. Files are written atomically.

Legs are coloured by the share of their stroke in use, ``|l - home| / (limit - home)``
towards the limit they approach: green at the home length, red at the limit.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._io import atomic_path
from .errors import EtzdError
from .kinematics import rotation_matrix

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .geometry import StewartPlatform

__all__ = ["animate", "plot_platform", "frame_count", "PLATFORM_COLOR"]

# Okabe & Ito colours; the platform's reddish purple appears nowhere else in the frame.
PLATFORM_COLOR = "#CC79A7"
_DESIRED, _ACTUAL, _BASE, _EVENT = "#0072B2", "#D55E00", "#555555", "#009E73"
_SUFFIXES = (".gif", ".mp4")
#: Largest resolution, dots per inch (a 6.4 x 6.0 inch frame of 3840 x 3600 pixels).
MAX_DPI = 600.0
#: Memory a GIF's frames may take: pillow holds every frame of a GIF until it writes the file
#: (one byte a pixel), so a GIF's frame count times its pixels is bounded by this, bytes.
MAX_GIF_BYTES = 2**30
#: Most frames of an MP4 (streamed to ffmpeg one at a time; bounds the time it takes).
MAX_MP4_FRAMES = 10**6
_EVENT_BINS = 800  # update events are drawn at most once per 1/800 of the time bar


def _check_result(result: Any) -> tuple[np.ndarray, ...]:
    arrays = []
    for name, width in (("t", None), ("pose_desired", 6), ("pose_actual", 6), ("leg_lengths", 6), ("updated", None)):
        try:
            arr = np.asarray(getattr(result, name), dtype=bool if name == "updated" else float)
        except AttributeError:
            raise EtzdError(f"result: has no attribute {name!r} (needs t, pose_desired, pose_actual, ...)") from None
        expected = (len(arrays[0]),) if arrays else (None,)
        shape = expected + ((width,) if width else ())
        if arr.ndim != len(shape) or (width and arr.shape[1] != width) or (arrays and arr.shape[0] != shape[0]):
            raise EtzdError(f"result.{name}: expected shape {shape}, got {arr.shape}")
        arrays.append(arr)
    t = arrays[0]
    if len(t) < 2 or not np.all(np.diff(t) > 0) or not np.all(np.isfinite(t)):
        raise EtzdError("result.t: expected at least 2 increasing finite sample times")
    return tuple(arrays)


def frame_count(t, fps: float, speed: float = 1.0) -> int:
    """Frames of an animation of a run.

    Parameters
    ----------
    t : array_like, shape (N,)
        The run's sample times, s (at least two).
    fps : float
        Frames per second.
    speed : float
        Simulated seconds per second of animation.

    Returns
    -------
    int
        ``round(fps * duration / speed)``, at least 1, with ``duration = t[-1] + (t[1] - t[0])``
        (the last sample's period included).
    """
    t = np.asarray(t, dtype=float)
    return max(1, round(fps * (t[-1] + (t[1] - t[0])) / speed))


class _Scene:
    """The artists of one view, built once and moved to sample ``k`` by :meth:`show`."""

    def __init__(self, ax3d, bar, result, platform: StewartPlatform) -> None:
        import matplotlib as mpl

        self.t, self.pose_d, self.pose_a, self.legs, self.updated = _check_result(result)
        self.ax, self.bar, self.platform = ax3d, bar, platform
        base = platform.base_joints
        self.order = np.argsort(np.arctan2(platform.platform_joints[:, 1], platform.platform_joints[:, 0]))
        ring = base[np.argsort(np.arctan2(base[:, 1], base[:, 0]))]
        ring = np.vstack([ring, ring[:1]])
        ax3d.plot(ring[:, 0], ring[:, 1], ring[:, 2], color=_BASE, lw=1.5, label="base")
        self.home = platform.home_leg_lengths
        self.cmap, self.norm = mpl.colormaps["RdYlGn_r"], mpl.colors.Normalize(0.0, 1.0)
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        # Fixed drawing order (no depth sorting): platform under the paths, legs on top.
        ax3d.computed_zorder = False
        self.plate = Poly3DCollection(
            [np.zeros((6, 3))], facecolor=PLATFORM_COLOR, edgecolor="#7A3B62", lw=1.0, alpha=0.85, zorder=2
        )
        self.plate.set_label("platform")
        ax3d.add_collection3d(self.plate)
        self.desired = ax3d.plot([], [], [], color=_DESIRED, lw=1.4, ls="--", label="desired centre path", zorder=3)[0]
        self.actual = ax3d.plot([], [], [], color=_ACTUAL, lw=1.6, label="actual centre path", zorder=3)[0]
        self.leg_lines = [ax3d.plot([], [], [], lw=2.5, solid_capstyle="round", zorder=4)[0] for _ in range(6)]
        self.centres = self.pose_a[:, :3] + [0.0, 0.0, platform.home_height]
        self.centres_d = self.pose_d[:, :3] + [0.0, 0.0, platform.home_height]
        self._limits()
        ax3d.figure.legend(
            *ax3d.get_legend_handles_labels(), loc="upper left", bbox_to_anchor=(0.01, 0.955), fontsize=8, ncol=2
        )
        cbar = ax3d.figure.colorbar(
            mpl.cm.ScalarMappable(self.norm, self.cmap), ax=ax3d, shrink=0.55, pad=0.12, aspect=25
        )
        cbar.set_label("leg stroke in use (0 home, 1 limit)", fontsize=8)
        self.title = ax3d.figure.text(0.5, 0.975, "", ha="center", va="top", fontsize=10)
        self.cursor = None
        if bar is not None:
            self._time_bar()

    @property
    def moving(self) -> list:
        """The artists :meth:`show` changes, in drawing order."""
        return [self.plate, self.desired, self.actual, *self.leg_lines, self.title] + (
            [self.cursor] if self.cursor is not None else []
        )

    def _limits(self) -> None:
        ax, p = self.ax, self.platform
        reach = max(np.max(np.linalg.norm(p.base_joints[:, :2], axis=1)), np.max(np.abs(self.centres[:, :2])) + 0.3)
        top = max(p.home_height + np.max(self.centres[:, 2] - p.home_height) + 0.1, p.home_height * 1.3)
        ax.set(xlim=(-reach, reach), ylim=(-reach, reach), zlim=(0.0, top))
        ax.set_box_aspect((2 * reach, 2 * reach, top), zoom=1.1)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.view_init(elev=22, azim=-60)

    def _time_bar(self) -> None:
        bar, t = self.bar, self.t
        end = t[-1] + (t[1] - t[0])
        events = t[self.updated]
        ticks = np.unique(np.floor(events / end * _EVENT_BINS)) * end / _EVENT_BINS
        bar.vlines(ticks, 0.0, 1.0, color=_EVENT, lw=0.8, label=f"updates ({len(events)})")
        self.cursor = bar.axvline(0.0, color="black", lw=2.0)
        bar.set(xlim=(0.0, end), ylim=(0.0, 1.0), yticks=[], xlabel="t (s)")
        bar.legend(loc="upper right", fontsize=7, framealpha=0.8)

    def stroke_fraction(self, lengths: np.ndarray) -> np.ndarray:
        """Share of the stroke in use, (6,) in [0, 1]: ``|l - home| / |limit - home|``."""
        p = self.platform
        limit = np.where(lengths >= self.home, p.max_leg_length, p.min_leg_length)
        return np.clip(np.abs(lengths - self.home) / np.abs(limit - self.home), 0.0, 1.0)

    def show(self, k: int) -> None:
        p, pose = self.platform, self.pose_a[k]
        joints = self.centres[k] + p.platform_joints @ rotation_matrix(pose[3:]).T
        colors = self.cmap(self.norm(self.stroke_fraction(self.legs[k])))
        for i, line in enumerate(self.leg_lines):
            seg = np.vstack([p.base_joints[i], joints[i]])
            line.set_data_3d(seg[:, 0], seg[:, 1], seg[:, 2])
            line.set_color(colors[i])
        self.plate.set_verts([joints[self.order]])
        self.desired.set_data_3d(*self.centres_d[: k + 1].T)
        self.actual.set_data_3d(*self.centres[: k + 1].T)
        self.title.set_text(f"t = {self.t[k]:.3f} s   x = {pose[0]:+.3f} m, y = {pose[1]:+.3f} m, z = {pose[2]:+.3f} m")
        if self.cursor is not None:
            self.cursor.set_xdata([self.t[k], self.t[k]])

    def draw_moving(self) -> None:
        """Draw only the moving artists over the restored background (the view never changes)."""
        self.plate.do_3d_projection()
        fig = self.ax.figure
        for artist in self.moving:
            fig.draw_artist(artist)


def _figure(result, platform: StewartPlatform, dpi: float) -> tuple[Figure, _Scene]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 6.0), dpi=dpi)
    FigureCanvasAgg(fig)
    ax3d = fig.add_axes((0.0, 0.13, 0.95, 0.76), projection="3d")
    bar = fig.add_axes((0.06, 0.075, 0.9, 0.045))
    return fig, _Scene(ax3d, bar, result, platform)


def _check_positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) or value <= 0:
        raise EtzdError(f"{name}: expected a positive finite number, got {value!r}")
    return float(value)


def _writer(path: Path, fps: float):
    from matplotlib import animation

    if path.suffix.lower() == ".gif":
        return animation.PillowWriter(fps=fps)
    if shutil.which("ffmpeg") is None or not animation.writers.is_available("ffmpeg"):
        raise EtzdError(f"{path}: writing MP4 needs ffmpeg on PATH (not found); write a .gif instead")
    return animation.FFMpegWriter(fps=fps, codec="h264", extra_args=["-pix_fmt", "yuv420p"])


def animate(
    result: Any,
    path: str | os.PathLike,
    platform: StewartPlatform,
    fps: float = 30,
    speed: float = 1.0,
    dpi: float = 80,
) -> Path:
    """Write an animation of a run: the hexapod, the centre's paths, the update events.

    Parameters
    ----------
    result : SimulationResult or any object with the same attributes
        ``t`` (N,), s; ``pose_desired``, ``pose_actual``, ``leg_lengths`` (N, 6), m and rad;
        ``updated`` (N,) bool.
    path : path-like
        ``.gif`` (pillow) or ``.mp4`` (ffmpeg on ``PATH``).
    platform : StewartPlatform
        The geometry the run used.
    fps : float
        Frames per second of the file.
    speed : float
        Simulated seconds per second of playback (2 plays twice as fast).
    dpi : float
        Resolution; the frame is 6.4 x 6.0 inches.

    Returns
    -------
    Path
        ``path``, holding :func:`frame_count` frames; frame ``j`` shows the sample nearest
        to ``t = j speed / fps``.
    """
    path = Path(path)
    if path.suffix.lower() not in _SUFFIXES:
        raise EtzdError(f"{path}: unknown animation format {path.suffix or '(none)'!r}; use .gif or .mp4")
    fps, speed, dpi = _check_positive("fps", fps), _check_positive("speed", speed), _check_positive("dpi", dpi)
    if dpi > MAX_DPI:
        raise EtzdError(f"dpi: {dpi:g} is above the limit {MAX_DPI:g}")
    t = _check_result(result)[0]
    _check_frames(path, float(fps * (t[-1] + (t[1] - t[0])) / speed), fps, speed, dpi)
    writer = _writer(path, fps) if path.suffix.lower() == ".mp4" else None
    fig, scene = _figure(result, platform, dpi)
    times = np.arange(frame_count(scene.t, fps, speed)) * speed / fps
    samples = [int(k) for k in _nearest(scene.t, times)]
    with atomic_path(path, suffix=path.suffix) as tmp:
        if writer is None:
            _write_gif(fig, scene, samples, tmp, fps)
        else:
            with writer.saving(fig, str(tmp), dpi):
                for k in samples:
                    scene.show(k)
                    writer.grab_frame()
    return path


def _check_frames(path: Path, frames: float, fps: float, speed: float, dpi: float) -> None:
    """Refuse an animation whose frames exceed the format's bound, before any frame is drawn."""
    if path.suffix.lower() == ".gif":
        pixels = round(6.4 * dpi) * round(6.0 * dpi)
        limit, why = MAX_GIF_BYTES // pixels, f"a GIF's frames are held in memory, {pixels / 2**20:.2g} MiB each"
    else:
        limit, why = MAX_MP4_FRAMES, "the bound of an MP4"
    if not frames <= limit:
        raise EtzdError(
            f"{path}: {frames:.3g} frames (fps {fps:g}, speed {speed:g}) is more than {limit} ({why}); "
            "raise --speed, lower --fps or --dpi"
        )


def _write_gif(fig: Figure, scene: _Scene, samples: list[int], path: Path, fps: float) -> None:
    """Blit: draw the static figure once, then per frame only the moving artists; pillow encodes."""
    from PIL import Image

    canvas = fig.canvas
    for artist in scene.moving:
        artist.set_animated(True)  # left out of the full draw
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    frames = []
    for k in samples:
        canvas.restore_region(background)
        scene.show(k)
        scene.draw_moving()
        frames.append(
            Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3]).quantize(255, Image.Quantize.FASTOCTREE)
        )
    for artist in scene.moving:
        artist.set_animated(False)
    frames[0].save(path, format="GIF", save_all=True, append_images=frames[1:], duration=round(1000 / fps), loop=0)


def _nearest(t: np.ndarray, times: np.ndarray) -> np.ndarray:
    right = np.clip(np.searchsorted(t, times), 1, len(t) - 1)
    return np.where(np.abs(t[right - 1] - times) <= np.abs(t[right] - times), right - 1, right)


def plot_platform(result: Any, t: float, platform: StewartPlatform, ax: Axes | None = None) -> Figure:
    """A still of the run at the sample nearest to time ``t`` (s), paths traced up to it.

    Parameters
    ----------
    result : SimulationResult
        The run.
    t : float
        Time, s, ``>= 0``.
    platform : StewartPlatform
        The geometry to draw.
    ax : matplotlib axes, optional
        A 3-D axes to draw in, without the time bar; otherwise a figure laid out like one frame of
        :func:`animate`.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    EtzdError
        For a negative or non-finite ``t``, or an ``ax`` that is not 3-D.
    """
    if isinstance(t, bool) or not isinstance(t, (int, float)) or not np.isfinite(t) or t < 0:
        raise EtzdError(f"t: expected a time >= 0 (s), got {t!r}")
    if ax is None:
        fig, scene = _figure(result, platform, dpi=100)
    else:
        if getattr(ax, "name", "") != "3d":
            raise EtzdError("plot_platform: ax must be a 3-D axes (projection='3d')")
        fig, scene = ax.figure, _Scene(ax, None, result, platform)
    scene.show(int(_nearest(scene.t, np.array([t]))[0]))
    return fig
