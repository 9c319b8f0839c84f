"""The sweep as an animation (GIF or MP4): the arm, its tool velocity ellipsoid, and sigma_min
against the elbow angle with a moving cursor.

Left: the arm as a 3-D line drawing (base, each joint frame's origin, the tool point), the path
the tool traces over the whole sweep, and the linear velocity ellipsoid ``{J_v q_dot :
|q_dot| <= 1 rad/s}`` centred on the tool, drawn to one fixed scale for every frame (stated in
the panel: 1 m/s per rad/s is drawn as ``scale_m`` metres), its smallest semi-axis in red. The
camera looks along the normal of the plane the arm moves in (the smallest principal direction
of all its points), tilted for depth. Right: sigma_min of every monitored kind against the
elbow angle (log scale, the sweep running left to right), the thresholds as labelled lines
that light up (orange, thick) while some kind's sigma_min is below them, each threshold
crossing of the record (``record.events``) marked once the cursor has passed it, and ticks
where a kind lost rank marked at the bottom edge.

The arm points and ellipsoids come from :class:`jacolab.run.replay.ArmReplay` (forward
kinematics of the record's URDF at the frames' ticks); every other number is the record's.
Frames are written with matplotlib's :class:`~matplotlib.animation.PillowWriter` (``.gif``) or
:class:`~matplotlib.animation.FFMpegWriter` (``.mp4``, with imageio-ffmpeg's bundled ffmpeg:
``pip install 'jacolab[animate]'``), on the Agg canvas: no display needed.
"""

from __future__ import annotations

import math
import os
import shutil
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import animation
from matplotlib.axes import Axes
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from numpy.typing import NDArray

from jacolab.errors import OutputError, SpecError
from jacolab.formatting import number
from jacolab.record.models import EvidenceRecord
from jacolab.report.figure_style import KIND_STYLE, kind_label
from jacolab.report.sweep_axes import SweepAxis, sweep_axis
from jacolab.run.replay import ArmReplay

FloatArray = NDArray[np.float64]
FrameProgress = Callable[[int, int], None]

ANIMATION_FORMATS = {".gif": "GIF (Pillow)", ".mp4": "MP4 (H.264, ffmpeg)"}
DEFAULT_FRAMES = 60
DEFAULT_FPS = 20.0
DEFAULT_DPI = 80
DPI_RANGE = (20, 300)
FPS_RANGE = (0.5, 60.0)
FIGSIZE_IN = (10.0, 4.6)
LIT: dict[str, Any] = {"color": "tab:orange", "linewidth": 2.6, "linestyle": "-", "alpha": 1.0}
UNLIT: dict[str, Any] = {"color": "0.55", "linewidth": 1.0, "linestyle": "--", "alpha": 0.9}
PALETTE_COLOURS = ("tab:orange", "tab:red", "tab:blue", "black", "0.15", "0.55", "white",
                   "#dbe7f1")
"""Colours every GIF palette holds (lit threshold, kinds, arm, greys, the ellipsoid's fill)."""
ELLIPSOID_FRACTION = 0.22
"""The largest semi-axis over the sweep is drawn at about this fraction of the arm's reach."""


def check_animation_target(path: Path, *, overwrite: bool = False,
                           protected: tuple[Path, ...] = ()) -> Path:
    """``path`` if an animation may be written there, else :class:`OutputError` (exit 2), before
    anything is drawn: a ``.gif`` or ``.mp4`` name, not a folder, device or FIFO; an existing
    file only with ``overwrite``; never one of ``protected`` (a record's listed artifacts, whose
    SHA-256 ``jacolab validate`` checks); in a folder that is or can be made, and is writable."""
    path = Path(path)
    suffix = path.suffix.lower()
    valid = ", ".join(f"{s} ({what})" for s, what in ANIMATION_FORMATS.items())
    if path.is_dir():
        raise OutputError(f"--out {path} is a folder; give a file name ending in {valid}.")
    if suffix not in ANIMATION_FORMATS:
        raise OutputError(f"--out {path}: unknown animation format "
                          f"{path.suffix or '(no suffix)'!r}; give a file name ending in {valid}.")
    if suffix == ".mp4":
        ffmpeg_path()  # no ffmpeg: say so before anything is loaded or drawn
    if path.exists() or path.is_symlink():
        if not path.is_file():
            raise OutputError(f"--out {path} exists and is not a regular file (a device, FIFO "
                              "or broken link); give a file name.")
        resolved = path.resolve()
        if any(resolved == p.resolve() for p in protected):
            raise OutputError(f"--out {path} is an artifact of the record (its SHA-256 is in "
                              "record.json and `jacolab validate` checks it); records are never "
                              "changed. Give another --out.")
        if not overwrite:
            raise OutputError(f"--out {path} exists; animations are not overwritten unless "
                              "asked: add --overwrite, or give another --out.")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"Cannot write the animation {path}: {exc.strerror} "
                          f"({exc.filename}).") from None
    if not os.access(path.parent, os.W_OK):
        raise OutputError(f"Cannot write the animation {path}: its folder is not writable.")
    return path


def check_rendering(fps: float, dpi: int) -> None:
    """Refuse a frame rate or resolution outside :data:`FPS_RANGE` / :data:`DPI_RANGE`."""
    if not (math.isfinite(fps) and FPS_RANGE[0] <= fps <= FPS_RANGE[1]):
        raise SpecError(f"--fps {fps:g} is not allowed: give frames per second between "
                        f"{FPS_RANGE[0]:g} and {FPS_RANGE[1]:g}.")
    if not DPI_RANGE[0] <= dpi <= DPI_RANGE[1]:
        raise SpecError(f"--dpi {dpi} is not allowed: give dots per inch between "
                        f"{DPI_RANGE[0]} and {DPI_RANGE[1]} (the frame is "
                        f"{FIGSIZE_IN[0]:g} x {FIGSIZE_IN[1]:g} in).")


def ffmpeg_path() -> str:
    """The ffmpeg binary for MP4: imageio-ffmpeg's bundled one (or the one its
    ``IMAGEIO_FFMPEG_EXE`` names), else ``ffmpeg`` on PATH; an :class:`OutputError` saying what
    to install otherwise."""
    try:
        import imageio_ffmpeg

        bundled: str | None = str(imageio_ffmpeg.get_ffmpeg_exe())
    except (ImportError, RuntimeError):
        bundled = None
    if bundled and os.path.isfile(bundled) and os.access(bundled, os.X_OK):
        return bundled
    found = shutil.which("ffmpeg")
    if found:
        return found
    raise OutputError("Writing .mp4 needs ffmpeg, and neither imageio-ffmpeg's bundled binary nor "
                      "an ffmpeg on PATH was found: `pip install 'jacolab[animate]'`, or write "
                      "a .gif instead (no extra needed).")


class _GifWriter(animation.PillowWriter):
    """PillowWriter fed the Agg canvas's pixels directly (:meth:`grab_rgba`), so a frame costs
    only the artists that move (the static background is drawn once and restored: blitting).

    Every frame is mapped to one shared 8-bit palette (made from the first, middle and last
    frames, no dithering), so a pixel that does not change keeps its index and the GIF stores
    only the region that moved: about half the size of a palette per frame, and no flicker.
    """

    _frames: list[Any]

    def grab_rgba(self, rgba: NDArray[np.uint8]) -> None:
        from PIL import Image

        self._frames.append(Image.fromarray(np.ascontiguousarray(rgba[..., :3]), "RGB"))

    def finish(self) -> None:
        from PIL import Image

        frames = self._frames
        picks = [frames[0], frames[len(frames) // 2], frames[-1]]
        width, height = picks[0].width, picks[0].height
        sample = Image.new("RGB", (width, height * (len(picks) + 1)), "white")
        for i, im in enumerate(picks):
            sample.paste(im, (0, i * height))
        # a band of the colours that must survive even when they are rare in the sample frames
        # (a threshold lit only mid-sweep, the Panda's): median cut weighs colours by area
        swatch = width // len(PALETTE_COLOURS)
        for i, colour in enumerate(PALETTE_COLOURS):
            sample.paste(tuple(round(255 * c) for c in to_rgb(colour)),
                         (i * swatch, len(picks) * height, (i + 1) * swatch, (len(picks) + 1)
                          * height))
        palette = sample.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
        self._frames = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in frames]
        super().finish()


class _Mp4Writer(animation.FFMpegWriter):
    """FFMpegWriter fed raw RGBA frames from the Agg canvas (:meth:`grab_rgba`)."""

    _proc: Any  # the ffmpeg subprocess MovieWriter.setup starts

    def grab_rgba(self, rgba: NDArray[np.uint8]) -> None:
        self._proc.stdin.write(np.ascontiguousarray(rgba).tobytes())


def movie_writer(path: Path, fps: float) -> _GifWriter | _Mp4Writer:
    """PillowWriter for ``.gif``, FFMpegWriter (H.264, yuv420p: what browsers play) for ``.mp4``;
    the frame size is made even for H.264 by matplotlib itself."""
    if Path(path).suffix.lower() == ".mp4":
        import matplotlib

        matplotlib.rcParams["animation.ffmpeg_path"] = ffmpeg_path()
        return _Mp4Writer(fps=fps, codec="libx264",  # type: ignore[arg-type]  # float fps works
                          extra_args=["-pix_fmt", "yuv420p"])
    return _GifWriter(fps=fps)  # type: ignore[arg-type]  # (stubs say int; 1000 / fps is used)


@dataclass
class AnimationInfo:
    """What each frame showed (for tests and the CLI): the record ticks drawn, the cursor's x
    read back from its artist (the elbow angle in deg on a sweep, else time in s: see
    :func:`jacolab.report.sweep_axes.sweep_axis`), the tool point drawn (m, world), which thresholds
    were lit (``record.config.thresholds`` order), the ellipsoid scale (m drawn per m/s), the
    frame size."""

    path: Path
    ticks: list[int]
    cursor_x: list[float] = field(default_factory=list)
    tool_m: list[list[float]] = field(default_factory=list)
    lit: list[list[bool]] = field(default_factory=list)
    scale_m: float = 0.0
    fps: float = DEFAULT_FPS
    dpi: int = DEFAULT_DPI
    size_px: tuple[int, int] = (0, 0)
    note: str = ""

    @property
    def frames(self) -> int:
        return len(self.ticks)


def nice_scale(value: float) -> float:
    """The 1-2-2.5-5 x 10^k number nearest below ``value`` (> 0)."""
    exp = math.floor(math.log10(value))
    for m in (5.0, 2.5, 2.0, 1.0):
        if m * 10**exp <= value:
            return m * 10**exp
    return 10**exp


def _view(points: FloatArray) -> tuple[float, float]:
    """(elev, azim) in degrees: looking along the normal of the plane the arm moves in (the
    smallest principal direction of all its points over the sweep), tilted a little for depth."""
    flat = points.reshape(-1, 3)
    normal = np.linalg.svd(flat - flat.mean(axis=0), full_matrices=False)[2][-1]
    if normal[2] < 0:
        normal = -normal
    elev = math.degrees(math.asin(min(1.0, float(normal[2]))))
    if elev > 60:  # the arm moves in a horizontal plane (the planar arm): seen from above
        return 65.0, -75.0
    azim = math.degrees(math.atan2(normal[1], normal[0]))
    return elev + 16.0, azim + 22.0


def _quads(centre: FloatArray, axes: FloatArray, n_u: int = 20, n_v: int = 10) -> FloatArray:
    """The ellipsoid ``centre + axes @ unit sphere`` as (n_u - 1)(n_v - 1) quadrilaterals."""
    u = np.linspace(0, 2 * np.pi, n_u)
    v = np.linspace(0, np.pi, n_v)
    sphere = np.stack([np.outer(np.cos(u), np.sin(v)), np.outer(np.sin(u), np.sin(v)),
                       np.outer(np.ones_like(u), np.cos(v))], axis=-1)  # n_u x n_v x 3
    pts = sphere @ axes.T + centre
    return np.stack([pts[:-1, :-1], pts[1:, :-1], pts[1:, 1:], pts[:-1, 1:]],
                    axis=2).reshape(-1, 4, 3)


def _ring(centre: FloatArray, a: FloatArray, b: FloatArray, n: int = 64) -> FloatArray:
    """Points (3 x n) of the ellipse ``centre + a cos t + b sin t``."""
    t = np.linspace(0, 2 * np.pi, n)
    return centre[:, None] + np.outer(a, np.cos(t)) + np.outer(b, np.sin(t))


def _scene_box(replay: ArmReplay, scale: float) -> tuple[FloatArray, FloatArray]:
    """Lower and upper corners (m) holding the arm and every drawn ellipsoid over the sweep,
    with a margin; each side at least a fifth of the longest, so a flat scene keeps depth."""
    axes = replay.directions * (replay.semi_axes_mps * scale)[:, None, :]
    # an ellipsoid's extent along world axis i is sqrt(sum_j axes[i, j]^2)
    extent = np.sqrt((axes**2).sum(axis=2))
    every = np.concatenate([replay.points_m.reshape(-1, 3), replay.tool_m + extent,
                            replay.tool_m - extent])
    lo, hi = every.min(axis=0), every.max(axis=0)
    span = hi - lo
    side = np.maximum(span, span.max() / 5) * 1.08
    mid = (lo + hi) / 2
    return mid - side / 2, mid + side / 2


def _sigma_floor(record: EvidenceRecord) -> float:
    """Lower y limit of the sigma_min panel: a decade below the smallest threshold, or below the
    data when it stays higher; a fall further down (a rank loss, 1e-16) leaves through it."""
    thresholds = record.config.thresholds or [1e-2]
    data_min = min(min(t.sigma_min) for t in record.traces.kinds.values())
    low = min(thresholds) / 10
    if data_min > low:
        low = data_min / 2
    return float(10 ** math.floor(math.log10(low)))


@dataclass
class _SigmaPanel:
    curves: list[Any]
    thresholds: dict[float, Any]
    markers: list[tuple[int, Any]]
    cursor: Any
    dots: dict[str, Any]

    def artists(self) -> list[Any]:
        """Drawn every frame, in this order (over the static axes)."""
        return [*self.thresholds.values(), *self.curves, *(m for _, m in self.markers),
                self.cursor, *self.dots.values()]


def _draw_sigma_panel(ax: Axes, record: EvidenceRecord, floor: float,
                      x_axis: SweepAxis) -> _SigmaPanel:
    """sigma_min against the sweep axis: the elbow angle when it moves one way, else time."""
    from matplotlib.lines import Line2D

    elbow = x_axis.values
    top = max(max(t.sigma_min) for t in record.traces.kinds.values())
    curves = []
    # redrawn every frame (over the lit thresholds): about 1000 points each is plenty for a
    # panel ~300 px wide; the last tick and each kind's minimum are always kept
    keep = set(range(0, len(elbow), max(1, len(elbow) // 1000))) | {len(elbow) - 1}
    keep |= {int(np.argmin(t.sigma_min)) for t in record.traces.kinds.values()}
    shown = np.array(sorted(keep))
    for kind, trace in record.traces.kinds.items():
        style = KIND_STYLE[kind]
        (line,) = ax.semilogy(elbow[shown],
                              np.maximum(np.asarray(trace.sigma_min)[shown], floor * 1e-3),
                              color=style["color"], linewidth=1.6, animated=True)
        curves.append(line)
        full_rank = min(trace.rows, len(record.robot.joint_names))
        lost = [k for k, r in enumerate(trace.rank) if r < full_rank]
        if lost:  # a tick mark per rank-deficient tick at the bottom edge, and what it was
            ax.plot(elbow[lost], np.full(len(lost), floor * 1.15), "|", color=style["color"],
                    markersize=8, markeredgewidth=2)
            ax.annotate(f"{kind}: rank {min(trace.rank)}", (float(elbow[lost[0]]), floor),
                        xytext=(-4, 9), textcoords="offset points", color=style["color"],
                        fontsize=7, ha="right", va="bottom")
    lines = {}
    for c in record.config.thresholds:
        lines[c] = ax.axhline(c, **UNLIT, animated=True)
        ax.annotate(f"{c:g}", (1.0, c), xycoords=("axes fraction", "data"), xytext=(3, 0),
                    textcoords="offset points", va="center", fontsize=8, color="0.25")
    markers = []
    for ev in record.events:
        (m,) = ax.plot([x_axis.at_event(ev)], [max(ev.sigma_min, floor)],
                       "v" if ev.direction == "down" else "^", color=KIND_STYLE[ev.kind]["color"],
                       markersize=7, markeredgecolor="k", markeredgewidth=0.6, visible=False,
                       animated=True)
        markers.append((ev.tick, m))
    pad = 0.02 * (float(elbow.max()) - float(elbow.min()) or 1.0)  # the cursor stays visible
    lo, hi = float(elbow.min()) - pad, float(elbow.max()) + pad
    ax.set_xlim((hi, lo) if elbow[0] > elbow[-1] else (lo, hi))
    ax.set_ylim(floor, top * 1.6)
    ax.set_xlabel(f"{record.robot.elbow_joint} [deg] (the sweep runs left to right)"
                  if x_axis.elbow else x_axis.label, fontsize=9)
    ax.set_ylabel("sigma_min [m/s per rad/s]", fontsize=9)
    ax.grid(alpha=0.3, which="major")
    ax.tick_params(labelsize=8)
    cursor = ax.axvline(float(elbow[0]), color="k", linewidth=1.2, animated=True)
    dots: dict[str, Any] = {
        kind: ax.plot([], [], "o", color=KIND_STYLE[kind]["color"], markersize=6,
                      markeredgecolor="k", markeredgewidth=0.6, animated=True)[0]
        for kind in record.traces.kinds}
    handles = [Line2D([], [], color=KIND_STYLE[k]["color"], linewidth=1.6,
                      label=f"sigma_min, {kind_label(record, k)}") for k in record.traces.kinds]
    handles += [Line2D([], [], **UNLIT, label="threshold"),
                Line2D([], [], **LIT, label="threshold, sigma_min below it"),
                Line2D([], [], marker="v", linestyle="", color="0.4", markeredgecolor="k",
                       label="crossing (record.events)")]
    ax.legend(handles=handles, loc="lower left", fontsize=7, framealpha=0.85)
    return _SigmaPanel(curves, lines, markers, cursor, dots)


def draw_animation(
    record: EvidenceRecord,
    replay: ArmReplay,
    path: Path,
    *,
    fps: float = DEFAULT_FPS,
    dpi: int = DEFAULT_DPI,
    progress: FrameProgress | None = None,
    writer_path: Path | None = None,
) -> AnimationInfo:
    """Draw one frame per tick of ``replay`` and write them to ``writer_path`` (default
    ``path``; the format follows ``path``'s suffix). Returns what each frame showed.

    The static parts (axes, ticks, labels, the tool's path) are drawn once; each frame restores
    them and draws only the moving artists (blitting on the Agg canvas): for lab-ur5's 60
    frames 10.8 s redrawing each whole frame, under 2 s blitted, measured on the same machine.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    check_rendering(fps, dpi)
    target = Path(writer_path or path)
    traces = record.traces
    ticks = [int(k) for k in replay.ticks]
    elbow = np.asarray(traces.elbow_deg)
    sigma: dict[str, FloatArray] = {kind: np.asarray(t.sigma_min)
                                    for kind, t in traces.kinds.items()}
    thresholds = record.config.thresholds

    fig = Figure(figsize=FIGSIZE_IN, dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax3: Any = fig.add_axes((-0.03, 0.13, 0.56, 0.76), projection="3d")
    ax_s = fig.add_axes((0.575, 0.13, 0.37, 0.74))

    base = replay.points_m[:, :1]
    reach = float(np.linalg.norm(replay.points_m - base, axis=2).max())
    biggest = float(replay.semi_axes_mps.max()) or 1.0
    scale = nice_scale(ELLIPSOID_FRACTION * reach / biggest)
    lo, hi = _scene_box(replay, scale)
    tool_path = replay.tool_m
    ax3.plot(tool_path[:, 0], tool_path[:, 1], tool_path[:, 2], color="0.55", linewidth=0.9,
             linestyle=":")
    ax3.scatter([0], [0], [0], marker="s", color="k", s=28)
    surface = Poly3DCollection(np.zeros((0, 4, 3)), facecolor=(0.12, 0.47, 0.71, 0.16),
                               edgecolor="none", animated=True)
    ax3.add_collection3d(surface)
    rings = [ax3.plot([], [], [], color="tab:blue", linewidth=0.9, alpha=0.85,
                      animated=True)[0] for _ in range(3)]
    (major,) = ax3.plot([], [], [], color="tab:blue", linewidth=1.4, animated=True)
    (minor,) = ax3.plot([], [], [], color="tab:red", linewidth=2.6, animated=True)
    (arm_line,) = ax3.plot([], [], [], "-o", color="0.15", linewidth=3.4, markersize=4.5,
                           markerfacecolor="w", markeredgecolor="0.15", animated=True)
    (tool_dot,) = ax3.plot([], [], [], "o", color="tab:red", markersize=7,
                           markeredgecolor="k", markeredgewidth=0.6, animated=True)
    ax3.set_xlim(lo[0], hi[0])
    ax3.set_ylim(lo[1], hi[1])
    ax3.set_zlim(lo[2], hi[2])
    ax3.set_box_aspect(tuple(hi - lo))  # one metre is as long on every axis
    elev, azim = _view(replay.points_m)
    ax3.view_init(elev, azim)
    for name, axis, side in zip("xyz", (ax3.xaxis, ax3.yaxis, ax3.zaxis), hi - lo, strict=True):
        axis.set_pane_color((0.96, 0.96, 0.96, 1.0))
        axis.label.set_text(f"{name} [m]")
        axis.label.set_fontsize(8)
        axis.labelpad = -4
        # a short side (the depth of a side view) gets 2 ticks: 4 would overlap
        axis.set_major_locator(MaxNLocator(4 if side > 0.4 * (hi - lo).max() else 2))
    ax3.tick_params(labelsize=6, pad=-3)
    if elev > 60:  # seen from above: the height axis would only clutter
        ax3.set_zticks([])
        ax3.zaxis.label.set_text("")
    weak = min(3, len(record.robot.joint_names)) - 1  # the smallest semi-axis that can move
    which = "smallest" if weak == 2 else "smaller (a 2-joint arm's is flat)"
    fig.text(0.01, 0.015, f"Velocity ellipsoid at the tool (|q_dot| <= 1 rad/s), to scale: "
             f"1 m/s drawn as {scale:g} m.\nRed: its {which} semi-axis, the position "
             "sigma_min. Dotted: the tool's path.", fontsize=7.5, color="0.2", va="bottom")
    elbow_name = record.robot.elbow_joint
    x_axis = sweep_axis(record)
    motion = (f"{elbow[0]:.4g} -> {elbow[-1]:.4g} deg" if x_axis.elbow else
              f"between {elbow.min():.4g} and {elbow.max():.4g} deg over "
              f"{traces.t_s[-1] - traces.t_s[0]:.3g} s")
    fig.text(0.01, 0.955, f"{record.lab} ({record.robot.name}, tool {record.robot.tool_link}): "
             f"{elbow_name} {motion}", fontsize=10, weight="bold")
    # the title is drawn once; only this line changes (text is most of a frame's cost)
    readout = fig.text(0.01, 0.91, "", fontsize=8.5, color="0.15", animated=True)
    floor = _sigma_floor(record)
    panel = _draw_sigma_panel(ax_s, record, floor, x_axis)
    info = AnimationInfo(path=Path(path), ticks=ticks, scale_m=scale, fps=fps, dpi=dpi,
                         note=replay.note)
    moving_3d = [surface, *rings, major, minor, arm_line, tool_dot]
    writer = movie_writer(path, fps)
    with writer.saving(fig, str(target), dpi):  # FFMpegWriter may resize to even pixels
        canvas.draw()
        background = canvas.copy_from_bbox(fig.bbox)
        width, height = canvas.get_width_height()
        info.size_px = (width, height)
        for i, k in enumerate(ticks):
            pts = replay.points_m[i]
            tool = pts[-1]
            semi = replay.semi_axes_mps[i]
            axes = replay.directions[i] * (semi * scale)  # columns: the drawn semi-axes
            surface.set_verts(_quads(tool, axes))
            for ring, (a, b) in zip(rings, ((0, 1), (0, 2), (1, 2)), strict=True):
                ring.set_data_3d(*_ring(tool, axes[:, a], axes[:, b]))
            for line, col in ((major, 0), (minor, weak)):
                ends = np.stack([tool - axes[:, col], tool + axes[:, col]], axis=1)
                line.set_data_3d(*ends)
            arm_line.set_data_3d(pts[:, 0], pts[:, 1], pts[:, 2])
            tool_dot.set_data_3d([tool[0]], [tool[1]], [tool[2]])
            x = float(x_axis.values[k])
            panel.cursor.set_xdata([x, x])
            for kind, dot in panel.dots.items():
                dot.set_data([x], [max(float(sigma[kind][k]), floor)])
            lowest = min(float(sigma[kind][k]) for kind in sigma)
            lit = [lowest < c for c in thresholds]
            for c, on in zip(thresholds, lit, strict=True):
                panel.thresholds[c].set(**(LIT if on else UNLIT))
            for tick, marker in panel.markers:
                marker.set_visible(tick <= k)
            values = ", ".join(f"{kind} {sigma[kind][k]:.3g}" for kind in sigma)
            readout.set_text(f"{elbow_name} = {number(elbow[k], 1, 'f')} deg, "
                             f"t = {traces.t_s[k]:.2f} s;  sigma_min {values} m/s per rad/s")

            canvas.restore_region(background)
            surface.do_3d_projection()
            for artist in moving_3d:
                ax3.draw_artist(artist)
            for artist in panel.artists():
                ax_s.draw_artist(artist)
            fig.draw_artist(readout)
            writer.grab_rgba(np.asarray(canvas.buffer_rgba()))
            info.cursor_x.append(float(panel.cursor.get_xdata()[0]))
            info.tool_m.append([float(v) for v in tool])
            info.lit.append(lit)
            if progress is not None:
                progress(i + 1, len(ticks))
    return info
