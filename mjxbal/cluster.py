"""Several processes, one job: JAX's distributed runtime (`jax.distributed`) makes
`jax.devices()` span every process, its CPU collectives run over gloo, and mjxbal's
batches (`batching.sharded_vmap`) then split their rows over every device of every
process. Each process runs the same program on the same host-side inputs (the grid, the
keys: numpy arrays, which JAX takes as replicated), computes its devices' rows, and
gathers what it must look at (`to_host`); only process 0 writes outputs and checkpoints.

A peer that dies must not leave the others waiting in a collective: a watchdog thread
in every process beats on the coordinator's key-value store and watches the others'
beats; when one stops for `peer_timeout` s (or the coordinator itself is gone), it prints
one line and ends the process (exit code 3). Importing this module does not import JAX."""
from __future__ import annotations

import dataclasses
import os
import sys
import threading
import time
from typing import Any

PEER_EXIT = 3
MAX_PROCESSES = 1024
_STOPPING = threading.Event()


@dataclasses.dataclass(frozen=True)
class Cluster:
    """Where this process stands in a multi-process job. `auto`: JAX's own detection of
    the cluster (Slurm, Open MPI, ...) fills in the rest."""

    coordinator: str = ""
    num_processes: int = 1
    process_id: int = 0
    auto: bool = False
    peer_timeout: float = 30.0

    @property
    def active(self) -> bool:
        return self.auto or self.num_processes > 1

    def local(self) -> bool:
        """All processes on this host (a localhost coordinator): they share its cores."""
        return self.coordinator.rsplit(":", 1)[0] in ("localhost", "127.0.0.1", "::1", "")

    def problem(self) -> str:
        """What is wrong with these flags, or ""."""
        if self.auto or self.num_processes == 1 and not self.coordinator:
            return ""
        if self.num_processes < 1 or not 0 <= self.process_id < self.num_processes:
            return (f"--process-id {self.process_id} must be in 0..{self.num_processes - 1} "
                    f"for --num-processes {self.num_processes}")
        host, _, port = self.coordinator.rpartition(":")
        if not host or not port.isdigit():
            return f"--coordinator {self.coordinator!r}: expected HOST:PORT"
        return ""


def env_defaults() -> dict[str, str]:
    """The MJXBAL_COORDINATOR / MJXBAL_NUM_PROCESSES / MJXBAL_PROCESS_ID variables as
    given (the flags' defaults, which the command line parses and checks like flags)."""
    env = os.environ
    return {"coordinator": env.get("MJXBAL_COORDINATOR", ""),
            "num_processes": env.get("MJXBAL_NUM_PROCESSES", "1"),
            "process_id": env.get("MJXBAL_PROCESS_ID", "0")}


def start(cluster: Cluster) -> None:
    """Join the cluster (before any other JAX work) and start the peer watchdog."""
    import jax

    jax.config.update("jax_cpu_collectives_implementation", "gloo")
    timeout = max(int(cluster.peer_timeout) * 4, 60)
    if cluster.auto:
        jax.distributed.initialize(initialization_timeout=timeout)
    else:
        jax.distributed.initialize(cluster.coordinator, cluster.num_processes,
                                   cluster.process_id, initialization_timeout=timeout,
                                   heartbeat_timeout_seconds=timeout)
    # eager work (a model put on a device) stays on this process's own first device
    jax.config.update("jax_default_device", jax.local_devices()[0])
    _Watchdog(cluster.peer_timeout).start()


def stop(cluster: Cluster | None) -> None:
    """Leave the cluster at the end of a job: the watchdog stands down, then JAX's
    shutdown waits for every process to get there (so none is taken for dead)."""
    if cluster is None or not cluster.active:
        return
    import jax

    _STOPPING.set()
    jax.distributed.shutdown()


_BARRIERS = [0]


def barrier(what: str, timeout_s: float = 3600.0) -> None:
    """Wait until every process gets here (on the coordinator, not over gloo). Put after
    each compile: a process that compiles slower (a cold cache, a busy host) would
    otherwise keep the others waiting in their first collective, whose set-up gives up
    after 30 s. Nothing in a single-process job."""
    import jax

    if jax.process_count() == 1:
        return
    from jax._src import distributed

    _BARRIERS[0] += 1
    distributed.global_state.client.wait_at_barrier(f"mjxbal/{_BARRIERS[0]}/{what}",
                                                    int(timeout_s * 1000))


def is_writer() -> bool:
    """Whether this process writes the job's files (process 0)."""
    import jax

    return jax.process_index() == 0


def to_host(tree: Any) -> Any:
    """`tree` as numpy arrays whole on this process: gathered from every process when
    they hold parts of it, else as it is."""
    import jax
    import numpy as np

    if jax.process_count() == 1:
        return tree
    from jax.experimental import multihost_utils

    def whole(x: Any) -> Any:
        if isinstance(x, jax.Array) and not x.is_fully_addressable:
            if x.is_fully_replicated:
                return np.asarray(x.addressable_data(0))
            return np.asarray(multihost_utils.process_allgather(x, tiled=True))
        return x

    return jax.tree.map(whole, tree)


class _Watchdog(threading.Thread):
    """Beats on the coordinator's key-value store every second and ends this process
    with one line when a peer's beat is older than `timeout` s or the store is gone."""

    def __init__(self, timeout: float):
        super().__init__(daemon=True, name="mjxbal-peer-watchdog")
        self.timeout = timeout

    def run(self) -> None:
        import jax
        from jax._src import distributed

        client, me, n = distributed.global_state.client, jax.process_index(), jax.process_count()
        seen = {p: time.monotonic() for p in range(n)}
        beats: dict[int, str] = {}
        while not _STOPPING.is_set():
            try:
                client.key_value_set(f"mjxbal/beat/{me}", str(time.time()), allow_overwrite=True)
                for p in range(n):
                    if p == me:
                        continue
                    beat = _beat(client, p)
                    if beat != beats.get(p):
                        beats[p], seen[p] = beat, time.monotonic()
            except Exception:  # noqa: BLE001 - the coordinator is gone: that ends the job
                if _STOPPING.is_set():
                    return
                _die("lost the coordinator process (it ended or its host is unreachable)")
            for p, t in seen.items():
                if p != me and time.monotonic() - t > self.timeout and not _STOPPING.is_set():
                    _die(f"process {p} stopped answering for {self.timeout:g} s "
                         "(it ended or its host is unreachable)")
            time.sleep(1.0)


PEER_SIGNS = ("Gloo", "Connection closed", "coordination service", "DEADLINE_EXCEEDED")


def end_if_peer_failed(cluster: Cluster | None, error: BaseException) -> None:
    """A collective that failed because a peer went away (JAX raises a runtime error
    naming gloo or the coordination service) ends this process with one line, exit code
    3, before the coordination service aborts it with a stack dump. Anything else: nothing."""
    if cluster is None or not cluster.active or _STOPPING.is_set():
        return
    text = str(error)
    if type(error).__name__ == "JaxRuntimeError" and any(s in text for s in PEER_SIGNS):
        first = text.strip().splitlines()[0][:160] if text.strip() else type(error).__name__
        _die(f"another process of the job went away ({first})")


def _beat(client: Any, process: int) -> str | None:
    """`process`'s last beat, None before its first."""
    try:
        return client.key_value_try_get(f"mjxbal/beat/{process}")
    except Exception as e:  # noqa: BLE001 - jaxlib raises one type for every status
        if "NOT_FOUND" in str(e) or "not found" in str(e).lower():
            return None
        raise


def _die(reason: str) -> None:
    print(f"mjxbal: error: {reason}; ending this process too", file=sys.stderr, flush=True)
    os._exit(PEER_EXIT)
