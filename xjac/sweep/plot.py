"""`xjac sweep --plot`: a map of one column over one or two numeric axes, one panel per value of the
other (categorical) axes, e.g. collision by obstacle position, one panel per method."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from xjac.errors import InputError
from xjac.reporting.plot import pyplot, save_png
from xjac.task.sweep import METRICS


def _numeric(rows: list[dict[str, Any]], field: str) -> bool:
    return all(isinstance(row[field], (int, float)) and not isinstance(row[field], bool) for row in rows)


#: the table's numeric columns, which --plot can map (the others are text)
TEXT = ("status", "verdict", "violations", "hit_kinds", "error")
MAPPABLE = tuple(name for name in METRICS if name not in TEXT)


def check_column(column: str) -> None:
    """Before the sweep runs: --column must name a numeric column (a text one ended the sweep in a
    traceback after every variant had been planned)."""
    if column not in MAPPABLE:
        raise InputError(
            [
                f"(command line):1:1: --column: {column!r} is not a numeric column of the table (one of: {', '.join(MAPPABLE)})"
            ]
        )


def write_map(rows: list[dict[str, Any]], fields: tuple[str, ...], column: str, output: Path) -> None:
    """The PNG map; InputError when the sweep has no numeric axis or the column is unknown."""
    numeric = [f for f in fields if _numeric(rows, f)]
    if not numeric or len(numeric) > 2:
        raise InputError([f"(command line):1:1: --plot: needs one or two numeric axes (the sweep has {len(numeric)})"])
    if not rows or column not in rows[0]:
        raise InputError([f"(command line):1:1: --column: {column!r} is not a column of the table"])
    groups = sorted({tuple(str(row[f]) for f in fields if f not in numeric) for row in rows})
    plt = pyplot()
    figure, axes = plt.subplots(1, len(groups), figsize=(4.2 * len(groups), 3.8), squeeze=False)
    for ax, group in zip(axes[0], groups, strict=True):
        chosen = [row for row in rows if tuple(str(row[f]) for f in fields if f not in numeric) == group]
        x = np.array([row[numeric[0]] for row in chosen], dtype=float)
        y = np.array([row[numeric[1]] for row in chosen], dtype=float) if len(numeric) == 2 else np.zeros(len(x))
        value = np.array([float(row[column]) if row[column] is not None else np.nan for row in chosen])
        scatter = ax.scatter(x, y, c=value, cmap="coolwarm", s=120, marker="s", edgecolors="k")
        ax.set_xlabel(numeric[0], fontsize=8)
        if len(numeric) == 2:
            ax.set_ylabel(numeric[1], fontsize=8)
        ax.set_title(", ".join(group) or column, fontsize=9)
        figure.colorbar(scatter, ax=ax, label=column)
    figure.tight_layout()
    save_png(figure, output, dpi=80)
