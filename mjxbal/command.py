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
from mjxbal import console, stack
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


def check_stack() -> None:
    """UsageError naming the installed member of the coupled stack (jax, jaxlib, mujoco,
    mujoco-mjx) that is not at its pin, with the command that fixes it; every command
    line calls it before anything else (`mjxbal.stack`)."""
    problem = stack.problem()
    if problem:
        raise UsageError(problem)


def fail(prog: str, message: str) -> int:
    """Print the one-line error and return the exit code for bad input."""
    print(f"{prog}: error: {message}", file=sys.stderr)
    return 2


def _csv_tuple(text: str) -> tuple[str, ...]:
    return tuple(x.strip() for x in text.split(",") if x.strip())


class Number:
    """An argparse `type` for a numeric flag with declared bounds (`settings.flag`'s
    positive / minimum / maximum): a value that is not a number of its kind, not finite
    or out of bounds is refused at parsing, in one line. With `many`, a comma-separated
    list of such numbers (a tuple)."""

    def __init__(self, opt: str, kind: type, positive: bool = False,
                 minimum: float | None = None, maximum: float | None = None,
                 many: bool = False):
        self.opt, self.kind, self.many = opt, kind, many
        self.bounds = {"positive": positive, "minimum": minimum, "maximum": maximum}
        self.__name__ = kind.__name__    # argparse names the type in its messages

    def one(self, text: str) -> float:
        try:
            value = self.kind(text)
        except ValueError:
            what = "an integer" if self.kind is int else "a number"
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        problem = settings_mod.number_problem(self.opt, value, self.bounds)
        if problem:
            raise argparse.ArgumentTypeError(problem.removeprefix(self.opt + " "))
        return value

    def __call__(self, text: str) -> float | tuple[float, ...]:
        if not self.many:
            return self.one(text)
        items = _csv_tuple(text)
        if not items:
            raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}")
        return tuple(self.one(x) for x in items)


def add_number(parser: argparse.ArgumentParser, opt: str, kind: type, default: Any, help: str,
               positive: bool = False, minimum: float | None = None,
               maximum: float | None = None, many: bool = False, **kwargs: Any) -> None:
    """A numeric flag (`many`: a comma-separated list) whose bounds are checked as it is
    parsed and shown in its --help."""
    number = Number(opt, kind, positive, minimum, maximum, many)
    shown = "" if default is None else f"default {default}; "
    parser.add_argument(opt, type=number, default=default, **kwargs,
                        help=f"{help} ({shown}{settings_mod.describe_bounds(number.bounds)})")


def add_settings_flags(parser: argparse.ArgumentParser, cls: type) -> None:
    """One flag per field of the settings dataclass `cls` made with `settings.flag`,
    with its default and help; a tuple field is a comma-separated list, a numeric one
    is checked against its bounds as it is parsed."""
    for f in dataclasses.fields(cls):
        if "help" not in f.metadata:
            continue
        opt, kind, meta = "--" + f.name.replace("_", "-"), type(f.default), f.metadata
        if kind in (int, float):
            add_number(parser, opt, kind, f.default, meta["help"], meta["positive"],
                       meta["minimum"], meta["maximum"], dest=f.name)
            continue
        convert = _csv_tuple if kind is tuple else kind
        shown = ",".join(f.default) if kind is tuple else f.default
        parser.add_argument(opt, dest=f.name, type=convert, default=f.default,
                            help=f"{meta['help']} (default {shown})")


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
    `Refused` job, or an XLA_FLAGS that XLA refuses, is one line and exit 2."""
    from mjxbal import devices as devices_mod

    problem = devices_mod.xla_flags_problem()
    if problem:
        return fail(prog, problem)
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
    env = cluster_mod.env_defaults()
    parser.add_argument("--coordinator", default=env["coordinator"],
                        help="HOST:PORT of process 0, for a job over several processes")
    add_number(parser, "--num-processes", int, env["num_processes"], "processes in the job",
               positive=True, maximum=cluster_mod.MAX_PROCESSES)
    add_number(parser, "--process-id", int, env["process_id"],
               "this process's number, 0 .. num-processes - 1", minimum=0,
               maximum=cluster_mod.MAX_PROCESSES - 1)
    parser.add_argument("--cluster", choices=("flags", "auto"), default="flags",
                        help="auto: let JAX detect the cluster (Slurm, Open MPI, ...)")
    add_number(parser, "--peer-timeout", float, 30.0,
               "s a silent peer process is waited for before the job ends", positive=True,
               maximum=86_400.0)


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
    else:
        cache.keep_off()
    return n_dev
