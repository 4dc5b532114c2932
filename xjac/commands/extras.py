"""Optional extras a command needs, checked before any work."""

from __future__ import annotations

import importlib
from pathlib import Path

from xjac.errors import UsageError


def require_extra(module: str, extra: str) -> None:
    """A UsageError (exit 2) when an optional extra is not installed, with the command that installs
    it: from a checkout, `pip install -e '.[extra]'`; else `pip install 'xjac[extra]'`."""
    try:
        importlib.import_module(module)
        return
    except ImportError:
        pass
    checkout = Path(__file__).resolve().parents[2]
    if (checkout / "pyproject.toml").is_file():
        hint = f"pip install -e '{checkout}[{extra}]'"
    else:
        hint = f"pip install 'xjac[{extra}]'"
    raise UsageError(f"xjac: this option needs the {extra!r} extra, which is not installed: {hint}")
