"""`xjac meet --plot`: the tips of the curves where two constraints both hold, over the workspace."""

from __future__ import annotations

from pathlib import Path

from xjac.atomic import atomic_output
from xjac.reporting.plot import pyplot
from xjac.section4.meet import Meeting


def write_meeting_plot(found: Meeting, names: list[str], reach: float, output: Path) -> None:
    """Each smooth segment's tips, labelled with its sheets A/B, inside the reach circle (PNG)."""
    plt = pyplot()
    figure, axis = plt.subplots(figsize=(7, 7), dpi=100)
    for s in found.segments:
        (line,) = axis.plot(s.tips[:, 0], s.tips[:, 1], lw=2)
        middle = s.tips[len(s.tips) // 2]
        axis.annotate(f"{s.sheets[0]}/{s.sheets[1]}", middle, color=line.get_color())
        axis.plot(*s.tips[0], "ko")
    axis.add_patch(plt.Circle((0, 0), reach, fill=False, ls=":", color="gray"))
    axis.set_aspect("equal")
    axis.set_title(f"where {names[0]} and {names[1]} both hold (sheets {names[0]}/{names[1]})")
    with atomic_output(output) as stream:
        figure.savefig(stream, format="png")
    plt.close(figure)
