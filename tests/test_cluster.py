"""Several processes, one sweep (`jax.distributed` over gloo on localhost): two processes
of one device each give the table of one process (tests/test_devices.py: = two devices); a
killed peer ends the run with one line instead of a hang; bad cluster flags are one
line, exit code 2. (nao's DQN sweep as two processes: tests/test_devices.py.)"""
import json
import socket
import subprocess
import sys
import time

import pytest

TINY = ["--robot", "ars", "--directions", "4", "--resolution", "8", "--max-impulse", "32",
        "--episodes", "3", "--envs", "8", "--seeds", "2", "--seed", "3", "--chunk", "8"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def start(out, port, process_id, *extra):
    return subprocess.Popen(
        [sys.executable, "-m", "mjxbal.sweep", *TINY, "--out", str(out),
         "--coordinator", f"localhost:{port}", "--num-processes", "2",
         "--process-id", str(process_id), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def rows(out):
    return json.loads((out / "sweep.json").read_text())["rows"]


@pytest.fixture(scope="module")
def two_processes(tmp_path_factory):
    out = tmp_path_factory.mktemp("cluster") / "two"
    port = free_port()
    procs = [start(out, port, i) for i in (1, 0)]
    try:
        results = [p.communicate(timeout=400) for p in procs]
    finally:
        for p in procs:
            p.kill()
    return out, procs, results


@pytest.mark.slow  # two processes compiling the sweep each: minutes
@pytest.mark.timeout(600)
def test_two_processes_give_the_one_process_table(two_processes, tmp_path):
    """Two processes of one device each give the table of one process on one device,
    which tests/test_devices.py finds equal to one process on two devices (one device
    here: the program the sweep tests compiled already, so the suite pays for it once)."""
    out, procs, results = two_processes
    assert [p.returncode for p in procs] == [0, 0], [r[1][-2000:] for r in results]
    worker, writer = results
    assert "on 2 device" in writer[1] and "process 0 wrote" in worker[0]
    assert "direction" in writer[0], "process 0 prints the table"
    meta = json.loads((out / "sweep.json").read_text())["meta"]
    assert meta["processes"] == 2
    one = tmp_path / "one"
    r = subprocess.run([sys.executable, "-m", "mjxbal.sweep", *TINY, "--devices", "1",
                        "--out", str(one)], capture_output=True, text=True, timeout=400)
    assert r.returncode == 0, r.stderr[-2000:]
    assert rows(out) == rows(one)


@pytest.mark.slow
@pytest.mark.parametrize("victim", [1, 0])
@pytest.mark.timeout(300)
def test_a_killed_peer_ends_the_run_with_one_line(two_processes, tmp_path, victim):
    """One process is killed (the other, or the coordinator itself) while the job
    compiles or trains: the survivor ends within its --peer-timeout (and a margin), with
    exit code 3 and one error line, rather than waiting for ever or dumping a stack."""
    port = free_port()
    marker = "compiling train segment" if victim == 1 else "train segment 1/"
    procs = {i: start(tmp_path / "cut", port, i, "--peer-timeout", "5") for i in (1, 0)}
    killed, survivor = procs[victim], procs[1 - victim]
    try:
        for line in killed.stderr:
            if marker in line:
                killed.kill()
                break
        t0 = time.monotonic()
        _, err = survivor.communicate(timeout=120)
        waited = time.monotonic() - t0
    finally:
        for p in procs.values():
            p.kill()
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("[")]
    assert survivor.returncode == 3 and len(lines) == 1 and "error:" in lines[0], err[-2000:]
    assert waited < 60


@pytest.mark.parametrize("args", [
    ["--num-processes", "2", "--process-id", "2", "--coordinator", "localhost:1234"],
    ["--num-processes", "2", "--process-id", "0", "--coordinator", "nohostport"],
])
def test_bad_cluster_flags_are_one_line(args, tmp_path):
    r = subprocess.run([sys.executable, "-m", "mjxbal.sweep", *args, "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=60)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and "error:" in lines[0], r.stderr
