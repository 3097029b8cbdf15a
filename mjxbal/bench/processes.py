"""`python -m mjxbal.bench --processes N`: the MJX loop alone as 1 process x 1 device,
1 process x N devices and N processes x 1 device (`jax.distributed` on localhost, the
processes launched here), one after the other on this host: what a second process buys
against a second device."""
from __future__ import annotations

import argparse
import json
import os

from mjxbal import command
from mjxbal.bench.throughput import bench_size


def _cluster_rates(args: argparse.Namespace, sizes: list[int], folder: str) -> list[dict]:
    """MJX steps/s of `args.processes` processes of one device each on this host."""
    import socket
    import subprocess
    import sys

    with socket.socket() as sock:
        sock.bind(("localhost", 0))
        port = sock.getsockname()[1]
    out = os.path.join(folder, "cluster.json")
    base = [sys.executable, "-m", "mjxbal.bench", "--robot", args.robots[0], "--sizes",
            ",".join(map(str, sizes)), "--chunk", str(args.chunk), "--repeats",
            str(args.repeats), "--mjx-only", "--json", out, "--coordinator",
            f"localhost:{port}", "--num-processes", str(args.processes)]
    procs = [subprocess.Popen(base + ["--process-id", str(i)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True)
             for i in range(args.processes)]
    errors = [p.communicate()[1] for p in procs]
    if any(p.returncode for p in procs):
        last = [e.strip().splitlines()[-1] for e in errors if e.strip()]
        raise command.Refused(f"the {args.processes}-process run failed: {last[:1]}")
    with open(out) as f:
        return json.load(f)["rows"]


def run_processes(args: argparse.Namespace, sizes: list[int], n_dev: int,
                  log: command.Log) -> str:
    """MJX alone per size: 1 process x 1 device, 1 process x N devices, N processes x 1
    device (N = --processes), run one after the other on this host."""
    import tempfile

    n = args.processes
    if n_dev < n:
        raise command.Refused(f"--processes {n}: this host gives {n_dev} device(s) to compare with")
    log(f"MJX alone: 1 process x 1 device, 1 x {n} devices, then {n} processes x 1 device")
    one = [bench_size(args.robots[0], b, args.chunk, 1, args.repeats, False) for b in sizes]
    many = [bench_size(args.robots[0], b, args.chunk, n, args.repeats, False) for b in sizes]
    with tempfile.TemporaryDirectory() as folder:
        procs = _cluster_rates(args, sizes, folder)
    lines = [f"{'batch':>6} {'1x1 steps/s':>12} {f'1x{n} dev':>10} {f'{n} proc':>10} "
             f"{'dev/1':>6} {'proc/1':>7}   (MJX physics steps/s; robot {args.robots[0]})"]
    rows = []
    for a, b, c in zip(one, many, procs, strict=True):
        r1, rd, rp = (x["mjx_physics_steps_per_s"] for x in (a, b, c))
        rows.append({"batch": a["batch"], "one_device": r1, f"devices_{n}": rd,
                     f"processes_{n}": rp, "speedup_devices": round(rd / r1, 3),
                     "speedup_processes": round(rp / r1, 3)})
        lines.append(f"{a['batch']:>6} {r1:>12.0f} {rd:>10.0f} {rp:>10.0f} {rd / r1:>6.2f} "
                     f"{rp / r1:>7.2f}")
    if args.json:
        from mjxbal.files import write_json
        write_json(args.json, {"robot": args.robots[0], "processes": n, "rows": rows,
                               "versions": command.versions()})
    return "\n".join(lines)
