"""`xjac animate`: a GIF that Pillow reads back frame by frame; frame times over any run."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image, ImageSequence

from tests.conftest import SAMPLE_RUNS
from xjac.reporting.animate import MAX_FRAMES, frame_times

XJAC = shutil.which("xjac")


@settings(max_examples=300, deadline=None)
@given(st.floats(0.0, 100.0), st.floats(1e-3, 1e3), st.floats(1.0, 60.0), st.floats(0.01, 100.0))
def test_frame_times_cover_the_run_in_order_and_stay_bounded(
    t0: float, length: float, fps: float, speed: float
) -> None:
    t = np.linspace(t0, t0 + length, 50)
    times = frame_times(t, fps, speed)
    assert 1 <= times.size <= MAX_FRAMES
    # the last frame is the last sample (it stopped before a stop's hit): kept as a regression
    assert times[0] == t[0] and times[-1] == t[-1] and np.all(np.diff(times) > 0)
    assert np.max(np.diff(times), initial=0.0) <= max(speed / fps, length / (MAX_FRAMES - 2)) + 1e-9


def test_a_gif_of_a_paper_example_reads_back_with_pillow(tmp_path: Path) -> None:
    assert XJAC
    out = tmp_path / "ex3_2.gif"
    done = subprocess.run(
        [XJAC, "animate", str(SAMPLE_RUNS / "ex3_2_singular.mcap"), "-o", str(out), "--fps", "10"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    with Image.open(out) as gif:
        assert gif.format == "GIF"
        frames = [np.asarray(frame.convert("RGB")) for frame in ImageSequence.Iterator(gif)]
        assert abs(gif.info["duration"] - 100) <= 1
    assert len(frames) >= 10 and frames[0].shape == (576, 480, 3)  # was 320 x 384, its title clipped
    assert np.std(frames[0]) > 5  # not blank
    assert any(np.any(frames[0] != frame) for frame in frames[1:])  # the arm moves
    assert int(done.stderr.split(": ")[-1].split()[0]) == len(frames)


def test_mp4_without_ffmpeg_and_a_bad_suffix_are_usage_errors_and_leave_nothing(tmp_path: Path) -> None:
    assert XJAC
    log = str(SAMPLE_RUNS / "ex3_2_singular.mcap")
    bad = subprocess.run([XJAC, "animate", log, "-o", str(tmp_path / "a.avi")], capture_output=True, text=True)
    assert bad.returncode == 2 and not (tmp_path / "a.avi").exists()
    if shutil.which("ffmpeg") is None:
        done = subprocess.run([XJAC, "animate", log, "-o", str(tmp_path / "a.mp4")], capture_output=True, text=True)
        assert done.returncode == 2 and "ffmpeg" in done.stderr and not (tmp_path / "a.mp4").exists()
    missing = subprocess.run(
        [XJAC, "animate", str(tmp_path / "none.mcap"), "-o", str(tmp_path / "b.gif")], capture_output=True, text=True
    )
    assert missing.returncode == 4 and not (tmp_path / "b.gif").exists()
