"""What every mjxbal command line shares: a parser that answers bad input in one line
(exit code 2), flags built from a settings dataclass, the output-folder check, version
info, the job runner with its console (`mjxbal.console`), and the start of JAX (devices,
compile cache). Importing this
module does not import JAX: arguments are checked before that cost is paid."""
from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import sys
from collections.abc import Callable, Sequence
from typing import Any

from mjxbal import cluster as cluster_mod
from mjxbal import console
from mjxbal import settings as settings_mod
from mjxbal.console import Log, add_console_flags  # noqa: F401  (re-exported for the CLIs)


class UsageError(Exception):
    """Bad input: reported as one line, exit code 2."""


class Refused(Exception):
    """A job that cannot go on as asked (e.g. a checkpoint it may not resume from):
    reported as one line, exit code 2."""


class OneLineParser(argparse.ArgumentParser):
    """argparse whose bad input raises `UsageError` (one line, no usage dump), so that a
    command's `main` returns 2 to the shell or to a caller in Python alike."""

    def error(self, message: str):  # type: ignore[override]
        raise UsageError(f"{message} (see --help)")


def fail(prog: str, message: str) -> int:
    """Print the one-line error and return the exit code for bad input."""
    print(f"{prog}: error: {message}", file=sys.stderr)
    return 2


def _csv_tuple(text: str) -> tuple[str, ...]:
    return tuple(x.strip() for x in text.split(",") if x.strip())


def add_settings_flags(parser: argparse.ArgumentParser, cls: type) -> None:
    """One flag per field of the settings dataclass `cls` made with `settings.flag`,
    with its default and help; a tuple field is a comma-separated list."""
    for f in dataclasses.fields(cls):
        if "help" not in f.metadata:
            continue
        kind = type(f.default)
        convert = _csv_tuple if kind is tuple else kind
        shown = ",".join(f.default) if kind is tuple else f.default
        parser.add_argument("--" + f.name.replace("_", "-"), dest=f.name, type=convert,
                            default=f.default, help=f"{f.metadata['help']} (default {shown})")


def settings_from(args: argparse.Namespace, cls: type) -> Any:
    """The settings dataclass filled from the parsed flags."""
    names = [f.name for f in dataclasses.fields(cls) if "help" in f.metadata]
    return cls(**{n: getattr(args, n) for n in names})


def parse_settings(parser: argparse.ArgumentParser, argv: Sequence[str] | None, cls: type,
                   default_out: str) -> tuple[argparse.Namespace, Any]:
    """Parse `argv` (with an --out flag), fill the settings dataclass `cls`, run its
    checks and check --out (default `default_out`) is writable. Returns the flags and
    the resolved settings; UsageError with the first problem."""
    args = parser.parse_args(argv)
    args.out = args.out or default_out
    found = settings_from(args, cls)
    problems = settings_mod.problems(found)
    if problems:
        raise UsageError(problems[0])
    check_writable(args.out)
    return args, found.resolved()


def run_job(prog: str, devices: int, job: Callable[[int, Log], str],
            flags: argparse.Namespace | None = None, log_dir: str | None = None,
            compile_cache: bool = True) -> int:
    """Start JAX on `devices` (0: all; with the persistent compile cache unless told
    not to), run `job(device count, log)` and print what it returns. `flags` carries
    --quiet/--verbose (`console.add_console_flags`); without --verbose the native
    libraries' messages go to `log_dir`/native.log. A device count JAX cannot give or a
    `Refused` job is one line and exit 2."""
    verbose = bool(getattr(flags, "verbose", False))
    cluster = cluster_from(flags) if hasattr(flags, "num_processes") else None
    path = None if verbose else console.default_log_path(log_dir, cluster)
    with console.native_messages_to(path):
        log = console.Console(quiet=bool(getattr(flags, "quiet", False)))
        try:
            n_dev = start_jax(devices, compile_cache, cluster)
        except ValueError as e:
            return fail(prog, f"--devices: {e}")
        try:
            result = job(n_dev, log)
        except Refused as e:
            return fail(prog, str(e))
        except Exception as e:
            cluster_mod.end_if_peer_failed(cluster, e)   # one line, exit 3, if so
            raise
        # on success only: a process that failed ends at once, its peers' watchdogs see it
        cluster_mod.stop(cluster)
    print(result)
    return 0


def check_writable(folder: str) -> None:
    """Make `folder` and check a file can be written there; UsageError if not."""
    try:
        os.makedirs(folder, exist_ok=True)
        probe = os.path.join(folder, ".write-test")
        with open(probe, "w"):
            pass
        os.unlink(probe)
    except OSError as e:
        raise UsageError(f"cannot write to --out {folder!r}: {e.strerror or e}") from None


def versions() -> dict[str, str]:
    """Versions of Python and of the packages a result depends on."""
    import importlib.metadata as md

    out = {"python": platform.python_version()}
    for pkg in ("jax", "jaxlib", "mujoco", "mujoco-mjx", "flax", "optax", "mjxbal"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def add_cluster_flags(parser: argparse.ArgumentParser) -> None:
    """--coordinator, --num-processes, --process-id, --cluster auto, --peer-timeout
    (defaults from MJXBAL_COORDINATOR, MJXBAL_NUM_PROCESSES, MJXBAL_PROCESS_ID)."""
    env = cluster_mod.from_env()
    parser.add_argument("--coordinator", default=env.coordinator,
                        help="HOST:PORT of process 0, for a job over several processes")
    parser.add_argument("--num-processes", type=int, default=env.num_processes,
                        help="processes in the job (default 1)")
    parser.add_argument("--process-id", type=int, default=env.process_id,
                        help="this process's number, 0 .. num-processes - 1")
    parser.add_argument("--cluster", choices=("flags", "auto"), default="flags",
                        help="auto: let JAX detect the cluster (Slurm, Open MPI, ...)")
    parser.add_argument("--peer-timeout", type=float, default=30.0,
                        help="s a silent peer process is waited for before the job ends")


def cluster_from(args: argparse.Namespace) -> cluster_mod.Cluster:
    """The cluster the flags describe; UsageError when they do not fit together."""
    found = cluster_mod.Cluster(args.coordinator, args.num_processes, args.process_id,
                                args.cluster == "auto", args.peer_timeout)
    problem = found.problem()
    if problem:
        raise UsageError(problem)
    return found


def start_jax(requested_devices: int, compile_cache: bool = True,
              cluster: cluster_mod.Cluster | None = None) -> int:
    """Start JAX for a command line: join `cluster` if it has several processes, one
    CPU device per core (shared among the processes of one host), `requested_devices`
    (0: all, of every process) checked against what JAX sees (ValueError with a one-line
    reason), and the persistent compile cache unless told not to. Returns the device
    count to use."""
    from mjxbal import compile_cache as cache
    from mjxbal import devices

    cores = devices.host_cores()
    if cluster is not None and cluster.active:
        share = cluster.num_processes if cluster.local() and not cluster.auto else 1
        cores = max(1, cores // share)
        devices.use_cpu_cores(cores)     # before JAX's backend starts in cluster.start
        cluster_mod.start(cluster)
    n_dev = devices.start(requested_devices, cores)
    if compile_cache:
        cache.enable()
    return n_dev
