"""`--scheduler`: refused before any work, in one marked line, when it is not an address or when
nothing there answers as a Dask scheduler (a silent server held a sweep until it hung up, then
ended in a traceback); a real scheduler is taken."""

from __future__ import annotations

import socket
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, run_xjac
from xjac.errors import InputError
from xjac.sweep.engine import SCHEDULER_FORM, check_scheduler

pytest.importorskip("distributed")


@pytest.fixture
def silent_server() -> Iterator[int]:
    """A TCP server that accepts connections and never says a word; yields its port."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    accepted: list[socket.socket] = []
    stop = threading.Event()

    def serve() -> None:
        server.settimeout(0.2)
        while not stop.is_set():
            try:
                accepted.append(server.accept()[0])
            except OSError:
                pass

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield server.getsockname()[1]
    stop.set()
    thread.join()
    for connection in accepted:
        connection.close()
    server.close()


def test_a_silent_server_is_refused_in_one_line(silent_server: int) -> None:
    sweep = TASKS / "sweeps" / "class4_position.yaml"
    done = run_xjac(
        "sweep", str(sweep), "-o", "never.csv", "--scheduler", f"tcp://127.0.0.1:{silent_server}", timeout=90
    )
    assert done.returncode == 4 and "Traceback" not in done.stderr, done.stderr
    [line] = done.stderr.strip().splitlines()
    assert line.startswith("(command line):1:1: --scheduler: no Dask scheduler answered at tcp://127.0.0.1:")
    assert not Path("never.csv").exists()


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=40))
@example("tcp://")
@example("tcp://host:99999")
@example("http://host:8786")
@example(" tcp://host:8786")
@example("tcp://host:8786/")
@example("tcp://host:0")
def test_anything_but_an_address_is_refused_by_its_form(text: str) -> None:
    if SCHEDULER_FORM.fullmatch(text) and 0 < int(SCHEDULER_FORM.fullmatch(text).group(3)) < 65536:  # type: ignore[union-attr]
        return  # a well-formed address: tried by connecting (above and below)
    with pytest.raises(InputError, match="expected tcp://HOST:PORT"):
        check_scheduler(text, 0.5)


SCHEDULER = """
import sys
from distributed import LocalCluster
cluster = LocalCluster(
    n_workers=1, threads_per_worker=1, dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}
)
print(cluster.scheduler_address, flush=True)
sys.stdin.read()  # until the test closes it
cluster.close()
"""


def test_a_sweep_runs_on_a_real_scheduler_given_by_its_address(tmp_path: Path) -> None:
    """A scheduler in another process (what --scheduler is for): the address passes the check and
    the sweep's rows come back from its worker."""
    server = subprocess.Popen(
        [sys.executable, "-c", SCHEDULER],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        assert server.stdout is not None
        address = server.stdout.readline().strip()  # waits for the cluster, not for a clock
        check_scheduler(address, 10.0)
        table = tmp_path / "rows.csv"
        sweep = TASKS / "sweeps" / "class4_position.yaml"
        done = run_xjac("sweep", str(sweep), "-o", str(table), "--scheduler", address, timeout=300)
        assert done.returncode == 0, done.stderr
        assert len(table.read_text().splitlines()) > 1
    finally:
        assert server.stdin is not None and server.stdout is not None
        server.stdin.close()
        server.wait(timeout=60)
        server.stdout.close()
