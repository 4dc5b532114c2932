"""`xjac animate`: the arm moving over its obstacles, from a log alone (GIF by Pillow, MP4 by ffmpeg).

Each frame: the obstacles, the whole reference path (dashed where the run did not reach), the tip's
trail, the arm, markers that appear when the run reaches a singularity hit, a collision, a violated
requirement or a switch, a time label, and a strip of sigma_min(J_e) with a moving cursor. Axes are
fitted to the motion (with the reach circle as context). Frames are drawn by matplotlib (Agg).
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.atomic import atomic_output
from xjac.errors import XjacError
from xjac.obstacles.disks import VIEWS, best_view, top_view
from xjac.reporting.analysis import Analysis
from xjac.reporting.plot import pyplot

MAX_FRAMES = 600  # a longer run is shown faster rather than in a huge file


class MissingTool(XjacError):
    """ffmpeg is not on PATH (MP4 output)."""


def frame_times(t: FloatArray, fps: float, speed: float) -> FloatArray:
    """The log times shown by each frame: every speed / fps seconds of the run, at most MAX_FRAMES,
    and the last sample's (the end, where a stopped run stopped) as the last frame."""
    step = max(speed / fps, (t[-1] - t[0]) / (MAX_FRAMES - 2)) if t[-1] > t[0] else 1.0
    count = int(np.floor((t[-1] - t[0]) / step)) + 1
    times = np.minimum(t[0] + step * np.arange(count), t[-1])
    return times if times[-1] >= t[-1] else np.append(times, t[-1])


def _markers(analysis: Analysis) -> list[tuple[float, FloatArray, str, str]]:
    """(time, tip position, colour, label) of everything worth a marker, from the report."""
    report, run = analysis.report, analysis.trajectory
    tips = analysis.problem.chain.joint_positions(run.theta)[:, -1, :]

    def tip_at(time: float) -> FloatArray:
        return tips[min(int(np.searchsorted(run.t, time)), len(tips) - 1)]

    out = [
        (float(h["time"]), np.array(h["tip"]), "red" if h["kind"] == "algorithmic" else "purple", h["kind"])
        for h in report["singularities"]
    ]
    out += [(float(s["time"]), tip_at(float(s["time"])), "green", "switch") for s in report["switches"]]
    out += [(float(v["first_time"]), tip_at(float(v["first_time"])), "orange", v["kind"]) for v in report["violations"]]
    return out


def render_frames(
    analysis: Analysis, fps: float, speed: float, trail: bool, on_frame: Callable[[int, int], None] | None = None
) -> list[Any]:
    """Every frame as a PIL image."""
    from PIL import Image

    problem, run, sigma = analysis.problem, analysis.trajectory, analysis.sigma_min_Je
    spatial = problem.chain.joint_positions(run.theta)
    view = best_view(spatial) if problem.chain.dimension == 3 else "top"  # a spatial arm: its widest view
    keep = list(VIEWS[view])
    positions = spatial[..., keep]  # (k, n + 1, 2)
    reference = problem.path.reference(np.linspace(0.0, problem.path.duration, 400))[0][:, keep]
    plt = pyplot()
    figure = plt.figure(figsize=(5.0, 6.0), dpi=96)  # 480 x 576
    grid = figure.add_gridspec(2, 1, height_ratios=[4, 1])
    space, strip = figure.add_subplot(grid[0]), figure.add_subplot(grid[1])
    reach = problem.chain.reach
    space.add_patch(plt.Circle(tuple(positions[0, 0]), reach, fill=False, ls=":", color="0.7"))
    shown = top_view(problem.obstacles, view)
    for _, center, radius in shown:
        space.add_patch(plt.Circle(center, radius, color="0.45", alpha=0.6))
    reached = problem.path.reference(run.t)[0][:, keep]
    space.plot(reference[:, 0], reference[:, 1], "--", color="0.6", lw=1)
    space.plot(reached[:, 0], reached[:, 1], "-", color="0.3", lw=1)
    every = np.vstack([positions.reshape(-1, 2), reference] + [np.array(center)[None, :] for _, center, _ in shown])
    low, high = every.min(axis=0), every.max(axis=0)
    middle, half = 0.5 * (low + high), 0.55 * max(float(np.max(high - low)), 0.2 * reach)
    space.set_xlim(middle[0] - half, middle[0] + half)
    space.set_ylim(middle[1] - half, middle[1] + half)
    space.set_aspect("equal")
    (arm,) = space.plot([], [], "-o", color="tab:blue", lw=3, ms=4)
    (path_line,) = space.plot([], [], "-", color="tab:cyan", lw=1)

    def title(k: int) -> str:
        return f"{problem.name}   t = {run.t[k]:.3f} s" + (f"  ({view} view)" if problem.chain.dimension == 3 else "")

    label = space.set_title(title(len(run.t) - 1), fontsize=9)  # laid out with its text: not clipped
    strip.semilogy(run.t, np.maximum(sigma, 1e-16), color="tab:red", lw=1)
    strip.set_ylabel("sigma_min(J_e)", fontsize=8)
    strip.set_xlabel("t [s]", fontsize=8)
    cursor = strip.axvline(run.t[0], color="k", lw=1)
    strip.tick_params(labelsize=7)
    figure.tight_layout()
    markers = _markers(analysis)
    drawn: set[int] = set()
    times = frame_times(run.t, fps, speed)
    frames: list[Any] = []
    for index, time in enumerate(times):
        k = min(int(np.searchsorted(run.t, time, side="right")) - 1, len(run.t) - 1)
        last = index == len(times) - 1  # the end: every marker, a stop's hit past the last sample too
        arm.set_data(positions[k, :, 0], positions[k, :, 1])
        if trail:
            path_line.set_data(positions[: k + 1, -1, 0], positions[: k + 1, -1, 1])
        for j, (when, where, colour, name) in enumerate(markers):
            if (when <= time + 1e-9 or last) and j not in drawn:
                space.plot(where[keep[0]], where[keep[1]], "x", color=colour, ms=10, mew=2)
                space.annotate(name, where[keep], fontsize=7, color=colour, xytext=(4, 4), textcoords="offset points")
                drawn.add(j)
        label.set_text(title(k))
        cursor.set_xdata([run.t[k], run.t[k]])
        figure.canvas.draw()
        rgba = np.asarray(figure.canvas.buffer_rgba())
        frames.append(Image.fromarray(rgba[..., :3].copy()))
        if on_frame is not None:
            on_frame(index + 1, len(times))
    plt.close(figure)
    return frames


def write_animation(
    analysis: Analysis,
    output: Path,
    fps: float,
    speed: float,
    trail: bool,
    on_frame: Callable[[int, int], None] | None = None,
) -> int:
    """Write a GIF (Pillow) or an MP4 (ffmpeg) atomically; returns the number of frames."""
    if output.suffix.lower() == ".mp4" and shutil.which("ffmpeg") is None:
        raise MissingTool("MP4 output needs ffmpeg on PATH (or write a .gif)")
    frames = render_frames(analysis, fps, speed, trail, on_frame)
    with atomic_output(output) as stream:
        if output.suffix.lower() == ".gif":
            first = frames[0]
            first.save(
                stream,
                format="GIF",
                save_all=True,
                append_images=frames[1:],
                duration=int(round(1000 / fps)),
                loop=0,
                optimize=True,
            )
        else:
            stream.write(_mp4(frames, fps))
    return len(frames)


def _mp4(frames: list[Any], fps: float) -> bytes:
    """Encode frames with ffmpeg (H.264 when available) through a temporary folder."""
    with tempfile.TemporaryDirectory() as folder:
        for k, frame in enumerate(frames):
            frame.save(Path(folder) / f"f{k:05d}.png")
        out = Path(folder) / "out.mp4"
        command = [
            "ffmpeg",
            "-loglevel",
            "error",
            "-y",
            "-framerate",
            f"{fps:g}",
            "-i",
            str(Path(folder) / "f%05d.png"),
            "-pix_fmt",
            "yuv420p",
            "-vf",
            "pad=ceil(iw/2)*2:ceil(ih/2)*2",
            str(out),
        ]
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            raise MissingTool(f"ffmpeg could not encode the MP4: {done.stderr.strip()[:200]}")
        return out.read_bytes()
