"""One batch size of the throughput bench: the robot's jitted training loop against
native MuJoCo on the same MJCF, the two engines taking turns, and the process's peak
memory. Timings live here and in the bench's output, never in tests."""
from __future__ import annotations

import time

from mjxbal import robots


def peak_rss_mib() -> float:
    """Peak resident memory of this process so far (VmHWM), MiB."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def control_steps_for(batch: int) -> int:
    """Enough control steps that each timed run does ~40k env steps of work."""
    return max(5, min(50, 40_000 // batch))


def bench_size(robot: str, batch: int, chunk: int, devices: int, repeats: int = 2,
               native_too: bool = True, frames: dict | None = None,
               hold_too: bool = False) -> dict:
    """MJX (the robot's training loop) against native MuJoCo at one batch size
    (`native_too` False: MJX alone, native's figures 0). Native replays `frames`
    (`bench.replay.record`), or without them holds the start pose (`bench.native`);
    `hold_too` with frames: the hold as well, in the same turns (`native_hold_*`)."""
    import jax

    from mjxbal.bench import native

    n_control = control_steps_for(batch)
    train, env = robots.part(robot, "bench").training_loop(batch, n_control, chunk, devices)
    key = jax.random.PRNGKey(0)
    t0 = time.perf_counter()
    compiled = jax.jit(train).lower(key).compile()
    compile_s = time.perf_counter() - t0
    jax.block_until_ready(compiled(key))  # warm the buffers
    if not native_too:
        best = min(_timed_call(compiled, 1 + r) for r in range(repeats))
        rate = batch * n_control * env.n_substeps / best
        return {"batch": batch, "mjx_physics_steps_per_s": round(rate, 1),
                "compile_s": round(compile_s, 2), "mjx_devices": devices}
    sides = _native_sides(env, frames, batch, n_control, hold_too)
    # The engines take turns, `repeats` times, and each keeps its best time: on a
    # shared machine a slow spell then hits all of them, not one, and the ratio stays honest.
    physics = batch * n_control * env.n_substeps
    mjx_s, best = float("inf"), {name: 0.0 for name in sides}
    for r in range(repeats):
        mjx_s = min(mjx_s, _timed_call(compiled, 1 + r))
        for name, side in sides.items():
            best[name] = max(best[name], side())
    mjx_rate = physics / mjx_s
    row = {"batch": batch, "control_steps": n_control, "chunk": min(chunk, batch),
           "mjx_physics_steps_per_s": round(mjx_rate, 1),
           "mjx_env_steps_per_s": round(mjx_rate / env.n_substeps, 1)}
    for name, rate in best.items():
        row[f"{name}_physics_steps_per_s"] = round(rate, 1)
        row[f"ratio_mjx_over_{name}"] = round(mjx_rate / rate, 4)
    return row | {"compile_s": round(compile_s, 2), "peak_rss_mib": round(peak_rss_mib(), 1),
                  "native_threads": native.threads(),
                  "native_work": "hold" if frames is None else "replay",
                  "mjx_devices": devices, "repeats": repeats}


def _native_sides(env, frames: dict | None, batch: int, n_control: int,
                  hold_too: bool) -> dict:
    """Each native side's timed run, returning its physics steps/s: `native` (the
    replay of `frames`, or the hold without them) and with `hold_too` `native_hold`."""
    from mjxbal.bench import native, replay

    m, n = env.mj_model, env.n_substeps
    hold = lambda: native.steps_per_second(m, batch, n_control, n)[0]  # noqa: E731
    if frames is None:
        return {"native": hold}
    sides = {"native": lambda: replay.steps_per_second(m, frames, batch, n_control, n)[0]}
    return sides | ({"native_hold": hold} if hold_too else {})


def _timed_call(compiled, seed: int) -> float:
    import jax

    t0 = time.perf_counter()
    jax.block_until_ready(compiled(jax.random.PRNGKey(seed)))
    return time.perf_counter() - t0
