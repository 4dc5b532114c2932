"""Benchmarks: `python -m bench` from the repository root prints JSON (last line: the summary)."""
