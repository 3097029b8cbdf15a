"""What a command line shows while it works: its own stamped lines, a progress bar per
long piece of work (rich's, when stderr is a terminal; one plain line per step when it
is not, e.g. a CI log), nothing but errors under --quiet. The native libraries' own
messages (XLA's, gloo's and MuJoCo's, written straight to file descriptors 1 and 2) go
to a log file unless --verbose: a normal run prints only mjxbal's lines.

`Console` is the `log` callable the runner and the studies are handed; a plain function
(`print`, a list's `append`) works there too, with plain progress lines."""
from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
import time
from typing import Any, Callable, Iterator

Log = Callable[[str], None]


def add_console_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quiet", action="store_true",
                        help="print only the result and errors (no progress)")
    parser.add_argument("--verbose", action="store_true",
                        help="also show XLA's and MuJoCo's own messages (else in a log file)")


class _Counted:
    """What every progress display counts: steps done and the seconds they took."""

    def __init__(self, what: str, total: int, steps_each: int):
        self.what, self.total, self.steps_each = what, total, steps_each
        self.done, self.seconds = 0, 0.0

    def _count(self, seconds: float) -> str:
        """Count one finished step; "N env steps/s" so far ("" when the steps are not
        env steps, e.g. the bench's batch sizes)."""
        self.done += 1
        self.seconds += seconds
        rate = self.done * self.steps_each / max(self.seconds, 1e-9)
        return f"{rate:,.0f} env steps/s" if self.steps_each else ""


class Lines(_Counted):
    """Progress as one stamped line per finished step: rate and ETA."""

    def __init__(self, log: Log, what: str, total: int, steps_each: int, start: int = 0):
        super().__init__(what, total, steps_each)
        self.log = log

    def tick(self, seconds: float, index: int, note: str = "") -> None:
        rate = self._count(seconds)
        eta = (self.total - index - 1) * self.seconds / self.done
        self.log(f"{self.what} {index + 1}/{self.total}: {rate and rate + ', '}"
                 f"ETA {eta:.0f} s{note and ', ' + note}")

    def close(self) -> None:
        pass


class Bar(_Counted):
    """Progress as a rich bar: done/total, elapsed, ETA, env steps/s."""

    def __init__(self, console: "Console", what: str, total: int, steps_each: int,
                 start: int = 0):
        from rich import progress as rp

        super().__init__(what, total, steps_each)
        self.console = console
        self.bar = rp.Progress(
            rp.TextColumn("{task.description}"), rp.BarColumn(), rp.MofNCompleteColumn(),
            rp.TimeElapsedColumn(), rp.TextColumn("ETA"), rp.TimeRemainingColumn(),
            rp.TextColumn("{task.fields[rate]}"), console=console.rich, transient=False)
        self.bar.start()
        self.task = self.bar.add_task(what, total=total, completed=start, rate="")
        console.live = self.bar

    def tick(self, seconds: float, index: int, note: str = "") -> None:
        shown = ", ".join(x for x in (self._count(seconds), note) if x)
        self.bar.update(self.task, completed=index + 1, rate=shown)

    def close(self) -> None:
        self.bar.stop()
        self.console.live = None


class Quiet(Lines):
    def tick(self, seconds: float, index: int, note: str = "") -> None:
        pass


class Console:
    """The `log` of a command line: stamped lines on stderr and progress bars; `quiet`
    silences both. Bars only when stderr is a terminal."""

    def __init__(self, quiet: bool = False, stream: Any = None, t0: float | None = None):
        self.quiet, self.stream = quiet, stream or sys.stderr
        self.t0 = time.perf_counter() if t0 is None else t0
        self.fancy = not quiet and self.stream.isatty()
        self.live: Any = None
        self.rich: Any = None
        if self.fancy:
            from rich.console import Console as RichConsole

            self.rich = RichConsole(file=self.stream, highlight=False)

    def __call__(self, msg: str) -> None:
        if self.quiet:
            return
        line = f"[{time.perf_counter() - self.t0:6.1f} s] {msg}"
        if self.live is not None:
            self.live.console.print(line, markup=False)
        else:
            print(line, file=self.stream, flush=True)

    def progress(self, what: str, total: int, steps_each: int, start: int = 0) -> Any:
        """A progress display for `total` steps of `steps_each` env steps, `start` done."""
        kind = Quiet if self.quiet else Bar if self.fancy else Lines
        return kind(self, what, total, steps_each, start)


def progress(log: Log, what: str, total: int, steps_each: int, start: int = 0) -> Any:
    """`log`'s own progress display if it is a `Console`, else plain lines through it."""
    if isinstance(log, Console):
        return log.progress(what, total, steps_each, start)
    return Lines(log, what, total, steps_each, start)


def default_log_path(folder: str | None, cluster: Any = None) -> str:
    """Where the native libraries' messages go: `folder`/native.log, or without a folder
    ~/.cache/mjxbal/native.log (native-<process id>.log in a multi-process job)."""
    folder = folder or os.path.join(os.path.expanduser("~"), ".cache", "mjxbal")
    os.makedirs(folder, exist_ok=True)
    name = f"native-{cluster.process_id}.log" if cluster is not None and cluster.active \
        else "native.log"
    return os.path.join(folder, name)


@contextlib.contextmanager
def native_messages_to(path: str | None) -> Iterator[None]:
    """Point file descriptors 1 and 2 (where XLA, gloo and MuJoCo write) at `path` while
    Python's own `sys.stdout` and `sys.stderr` keep the terminal; restored after.
    `path` None: nothing changes."""
    if path is None:
        yield
        return
    target = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    kept = []
    for fd, name in ((1, "stdout"), (2, "stderr")):
        stream = getattr(sys, name)
        stream.flush()
        terminal = os.dup(fd)
        setattr(sys, name, io.TextIOWrapper(os.fdopen(os.dup(terminal), "wb", buffering=0),
                                            write_through=True,
                                            encoding=stream.encoding or "utf-8",
                                            errors="backslashreplace"))
        os.dup2(target, fd)
        kept.append((fd, name, stream, terminal))
    os.close(target)
    try:
        yield
    finally:
        for fd, name, stream, terminal in kept:
            getattr(sys, name).flush()
            getattr(sys, name).close()
            setattr(sys, name, stream)
            os.dup2(terminal, fd)
            os.close(terminal)
