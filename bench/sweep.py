"""Sweep throughput: `python -m bench.sweep [VARIANTS]` (default 200), all in one run.

Variants per second for a random sweep of the class IV example (obstacle position), on a Dask
LocalCluster with 1 worker and with 2 workers (cluster start-up included), against a shell loop of
`xjac plan` processes over the first SHELL variants (one process each, as a user would script it).
Prints one JSON line per measurement and a summary line with the ratios.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from xjac.sweep.engine import run_sweep
from xjac.task.sweep import load_sweep, read_base, variant_problem

VARIANTS = int(sys.argv[1]) if len(sys.argv) > 1 else 200
SHELL = 20
ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        here = Path(folder)
        shutil.copy(ROOT / "tasks" / "avoid_class4.yaml", here / "avoid_class4.yaml")
        spec = here / "bench_sweep.yaml"
        spec.write_text(
            f"base: avoid_class4.yaml\nrandom:\n  n: {VARIANTS}\n  seed: 7\n  ranges:\n"
            '    "obstacles[0].center[0]": [2.0, 2.6]\n    "obstacles[0].center[1]": [-0.3, 0.3]\n'
        )
        sweep = load_sweep(spec)
        rates = {}
        for workers in (1, 2):
            begin = time.perf_counter()
            run_sweep(sweep, here / f"w{workers}.csv", workers=workers)
            seconds = time.perf_counter() - begin
            rates[workers] = VARIANTS / seconds
            print(
                json.dumps(
                    {"workers": workers, "variants": VARIANTS, "seconds": seconds, "variants_per_s": rates[workers]}
                )
            )
        script = shutil.which("xjac")
        base = read_base(here / "avoid_class4.yaml")
        begin = time.perf_counter()
        for variant in sweep.variants[:SHELL]:
            task = here / f"v{variant.id}.yaml"
            problem = variant_problem(here / "avoid_class4.yaml", base, variant)  # the same variant, as a file
            x, y = problem.obstacles[0].center
            text = (
                (here / "avoid_class4.yaml")
                .read_text()
                .replace("center: [2.3, 0.0], radius", f"center: [{x!r}, {y!r}], radius")
            )
            task.write_text(text)
            subprocess.run([script or "xjac", "plan", str(task), "--json"], capture_output=True, check=False)
        shell = SHELL / (time.perf_counter() - begin)
        print(json.dumps({"shell_loop_variants": SHELL, "variants_per_s": shell}))
        print(
            json.dumps(
                {
                    "variants": VARIANTS,
                    "dask_1_worker_per_s": rates[1],
                    "dask_2_workers_per_s": rates[2],
                    "shell_loop_per_s": shell,
                    "two_workers_over_one": rates[2] / rates[1],
                    "one_worker_over_shell_loop": rates[1] / shell,
                    "two_workers_over_shell_loop": rates[2] / shell,
                }
            )
        )


if __name__ == "__main__":
    main()
