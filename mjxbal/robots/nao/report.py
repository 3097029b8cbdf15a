"""Numbers and figures of the `nao` study: JSON + CSV tables and the paper's Figures 5-9
(plus the sole and DQN-variant comparisons), each file written atomically."""
from __future__ import annotations

import os
import warnings
from typing import Any

import jax
import numpy as np

from mjxbal.agents.adhoc import AdhocConfig
from mjxbal.envs.nao.env import ARMS_DOWN
from mjxbal.files import pyplot, save_figure, write_csv, write_json
from mjxbal.robots.nao import execution
from mjxbal.robots.nao.study import ADHOC_RANGES
from mjxbal.runner import readings
from mjxbal.runner.readings import Claim, Reading

PAPER_ROW = "eps0=1.0"


def _rows(labels: list[str], name: str) -> np.ndarray:
    return np.array([i for i, lab in enumerate(labels) if lab == name])


def _masked(trace: Any, rows: Any = slice(None)) -> tuple[np.ndarray, np.ndarray]:
    """(torso pitch, shoulder - arms down) per step, NaN once the episode has ended."""
    obs, alive = np.asarray(trace.obs)[rows], np.asarray(trace.alive)[rows] > 0
    obs = obs.reshape((-1,) + obs.shape[-2:])
    alive = alive.reshape(obs.shape[:2])
    return (np.where(alive, obs[..., 0], np.nan), np.where(alive, obs[..., 2] - ARMS_DOWN, np.nan))


def _greedy_metrics(greedy: Any, rows: np.ndarray, dt: float) -> dict[str, float]:
    obs = np.asarray(greedy.obs)[rows]              # (runs, starts, T, 3)
    actions = np.asarray(greedy.actions)[rows]      # (runs, starts, T)
    valid = np.asarray(greedy.alive)[rows] > 0
    end = np.asarray(greedy.end_step)[rows]
    failed = np.asarray(greedy.failed)[rows] > 0
    steps = obs.shape[-2]
    # pitch just before the end of each fallen rollout: which way it fell
    last = np.take_along_axis(obs[..., 0], np.clip(end - 1, 0, steps - 1)[..., None], -1)[..., 0]
    return {
        "greedy_time_balanced_s": round(float(end.mean() * dt), 3),
        "greedy_full_length_fraction": round(float((~failed).mean()), 3),
        "forward_action_fraction": round(float((actions == 1)[valid].mean()), 3),
        "mean_shoulder_offset_rad": round(float((obs[..., 2] - ARMS_DOWN)[valid].mean()), 4),
        "fell_backward_fraction": (round(float((last[failed] < 0).mean()), 3)
                                   if failed.any() else None),
    }


def group_summary(group: Any, name: str) -> dict[str, Any]:
    """Training and greedy-evaluation figures of the rows of `group` labelled `name`."""
    rows = _rows(group.labels, name)
    dt = group.env.dt
    lengths = np.asarray(group.runs.episode_lengths, float)[rows] * dt
    done = np.asarray(group.runs.episodes_done)[rows]
    out = {
        "runs": len(rows), "episodes_done_min": int(done.min()),
        "time_balanced_mean_s": round(float(lengths.mean()), 3),
        "time_balanced_std_over_runs_s": round(float(lengths.mean(1).std()), 3),
        "first_10_episodes_s": round(float(lengths[:, :10].mean()), 3),
        "last_20_episodes_s": round(float(lengths[:, -20:].mean()), 3),
        "episodes_under_5s_fraction": round(float((lengths < 5.0).mean()), 3),
        "longest_episode_s": round(float(lengths.max()), 2),
        "env_steps": int(np.asarray(group.runs.env_steps)[rows].sum()),
    }
    out["gradient_steps_mean"] = round(float(np.asarray(group.runs.updates)[rows].mean()), 1)
    if group.min_replay is not None:  # episodes ended before the memory held the warm-up
        steps = np.cumsum(np.asarray(group.runs.episode_lengths)[rows], axis=1)
        warm = np.asarray(group.min_replay)[rows][:, None]
        out["warm_up_episodes_mean"] = round(float((steps < warm).sum(1).mean()), 1)
    per_run = lengths.mean(1)
    half = 1.96 * per_run.std(ddof=1) / np.sqrt(len(per_run)) if len(per_run) > 1 else 0.0
    out["time_balanced_ci95_s"] = [round(float(per_run.mean() - half), 3),
                                   round(float(per_run.mean() + half), 3)]
    out |= _greedy_metrics(group.greedy, rows, dt)
    if group.executions is not None:
        out |= _execution_metrics(jax.tree.map(lambda x: np.asarray(x)[rows], group.executions),
                                  dt)
    return out


def _execution_metrics(ex: Any, dt: float) -> dict[str, Any]:
    """How the fixed-length executions on the stand went (`execution.scores`)."""
    sc = execution.scores(ex, dt)
    first = sc["first_contact_s"]
    return {"executions": int(first.size),
            "execution_off_poles_fraction": round(float(np.isinf(first).mean()), 3),
            "execution_first_contact_median_s": round(float(np.median(first)), 2),
            "execution_recoveries_mean": round(float(sc["recoveries"].mean()), 3),
            "execution_recovered_once_fraction": round(float((sc["recoveries"] > 0).mean()), 3),
            "execution_recovered_or_off_fraction": round(float(((sc["recoveries"] > 0)
                                                                | np.isinf(first)).mean()), 3),
            "execution_grows_fraction": round(float(sc["grows"].mean()), 3)}


def _band(ax: Any, t: np.ndarray, values: np.ndarray, label: str) -> None:
    """Mean +- std over axis 0 (NaN-aware: ended runs leave the average)."""
    with warnings.catch_warnings():  # all-NaN columns (every run down) stay NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        mean, std = np.nanmean(values, 0), np.nanstd(values, 0)
    line, = ax.plot(t, mean, label=label)
    ax.fill_between(t, mean - std, mean + std, alpha=0.25, color=line.get_color())


def _trace_figure(path: str, t: np.ndarray, torso: np.ndarray, shoulder: np.ndarray,
                  title: str) -> None:
    fig, ax = pyplot().subplots(figsize=(8, 4))
    _band(ax, t, torso, "torso pitch (rad)")
    _band(ax, t, shoulder, "shoulder - pi/2 (rad)")
    ax.set_xlabel("time (s)")
    ax.set_title(title)
    ax.legend()
    save_figure(fig, path)


def adhoc_section(traces: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """Figure 5 and the fall times of the ad-hoc controller and of arms held still."""
    dt = AdhocConfig().period
    section: dict[str, Any] = {}
    for policy, trace in traces.items():
        end = np.asarray(trace.end_step) * dt
        section[policy] = {
            "runs": int(end.size), "fell_fraction": round(float(np.asarray(trace.failed).mean()), 3),
            "time_to_fall_mean_s": round(float(end.mean()), 3),
            "time_to_fall_min_max_s": [round(float(end.min()), 3), round(float(end.max()), 3)]}
    torso, shoulder = _masked(traces["adhoc"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        amp = np.nanmax(np.abs(torso), axis=0)
    per_second = round(1.0 / dt)
    section["adhoc"]["torso_amplitude_per_second"] = [
        round(float(np.nanmax(amp[i:i + per_second])), 3)
        for i in range(0, min(len(amp), 3 * per_second), per_second)
        if np.isfinite(amp[i:i + per_second]).any()]
    _trace_figure(os.path.join(out_dir, "nao_adhoc_trace.png"), np.arange(torso.shape[1]) * dt,
                  torso, shoulder, f"nao ad-hoc controller (Algorithm 1), {torso.shape[0]} runs, "
                  "mean +- std of the runs still up (paper Fig. 5)")
    return section


def passive_section(falls: list[Any], chosen: str, out_dir: str) -> dict[str, Any]:
    """Each candidate sole's radii and passive falls (`soles.PassiveFall`), as CSV too."""
    rows = {f.name: {"back_radius_m": round(f.back_radius, 4),
                     "front_radius_m": round(f.front_radius, 4),
                     "com_height_m": round(f.com_height, 4),
                     "nudged_forward_falls_s": round(f.forward_s, 2),
                     "nudged_forward_falls": {1: "forward", -1: "backward", 0: "stays up"}[f.forward_sign],
                     "nudged_backward_falls_s": round(f.backward_s, 2),
                     "nudged_backward_falls": {1: "forward", -1: "backward", 0: "stays up"}[f.backward_sign],
                     "meets_constraints": f.meets, "chosen": f.name == chosen} for f in falls}
    write_csv(os.path.join(out_dir, "nao_soles_passive.csv"),
              [{"sole": n} | r for n, r in rows.items()])
    return rows


def adhoc_sweep_section(sweeps: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """The ad-hoc scaling on each sole: execution scores and a figure of traces."""
    dt = AdhocConfig().period
    labels = [f"angle_range {r}" for r in ADHOC_RANGES] + ["arms still"]
    section = {sole: {lab: _execution_metrics(jax.tree.map(lambda x, i=i: np.asarray(x)[i], ex), dt)
                      for i, lab in enumerate(labels)} for sole, ex in sweeps.items()}
    fig, axes = pyplot().subplots(len(sweeps), len(labels), figsize=(3.2 * len(labels),
                                                                     2.4 * len(sweeps)),
                                  sharex=True, sharey=True, squeeze=False)
    for r, (sole, ex) in enumerate(sweeps.items()):
        pitch = np.asarray(ex.pitch)
        t = np.arange(pitch.shape[-1]) * dt
        for c, lab in enumerate(labels):
            for k in range(min(4, pitch.shape[1])):
                axes[r, c].plot(t, pitch[c, k], lw=0.8)
            axes[r, c].set_title(f"{sole[:28]}\n{lab}", fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.suptitle("nao ad-hoc controller on the stand: torso pitch (rad), 4 starts per panel")
    save_figure(fig, os.path.join(out_dir, "nao_adhoc_sweep.png"))
    return section


def _training_curves(g: Any, names: list[str], out_dir: str) -> None:
    """Per-episode time balanced as CSV; Figures 6 and 9."""
    dt = g.env.dt
    lengths = {n: np.asarray(g.runs.episode_lengths, float)[_rows(g.labels, n)] * dt
               for n in names}
    write_csv(os.path.join(out_dir, "nao_dqn_time_balanced.csv"), [
        {"group": n, "episode": ep, "mean_s": round(float(x[:, ep].mean()), 4),
         "std_s": round(float(x[:, ep].std()), 4)}
        for n, x in lengths.items() for ep in range(x.shape[1])])
    eps_names = [n for n in names if n.startswith("eps0=")]
    if not eps_names:
        return
    plt = pyplot()
    ep = np.arange(1, next(iter(lengths.values())).shape[1] + 1)
    fig, ax = plt.subplots(figsize=(8, 4))
    _band(ax, ep, lengths[PAPER_ROW], "eps0 = 1.0")
    ax.set(xlabel="episode", ylabel="time balanced (s)",
           title=f"nao DQN while training, {len(lengths[PAPER_ROW])} runs, mean +- std (paper Fig. 6)")
    save_figure(fig, os.path.join(out_dir, "nao_dqn_training.png"))
    fig, ax = plt.subplots(figsize=(8, 4))
    k = min(5, len(ep))  # moving average over 5 episodes, for legibility
    for n in eps_names:
        smooth = np.convolve(lengths[n].mean(0), np.ones(k) / k, mode="valid")
        ax.plot(ep[k - 1:], smooth, label=f"{n} (mean {lengths[n].mean():.2f} s)")
    ax.set(xlabel="episode", ylabel="time balanced (s), 5-episode average",
           title="nao DQN: initial exploration rate compared (paper Fig. 9)")
    ax.legend()
    save_figure(fig, os.path.join(out_dir, "nao_eps0.png"))


def _snapshot_section(g: Any, out_dir: str) -> dict[str, Any]:
    """Figure 8: greedy rollouts of the eps0 = 1 nets saved during training."""
    dt = g.env.dt
    steps = g.runs.snapshot_steps
    reached = np.asarray(g.runs.snapshot_reached)[_rows(g.labels, PAPER_ROW)]
    fig, axes = pyplot().subplots(len(steps), 1, figsize=(8, 2.2 * len(steps)), sharex=True)
    axes = np.atleast_1d(axes)
    section = {}
    for k, (ax, n) in enumerate(zip(axes, steps, strict=True)):
        trace = jax.tree.map(lambda x, k=k: np.asarray(x)[:, k], g.snapshots)
        torso, shoulder = _masked(trace)
        t = np.arange(torso.shape[1]) * dt
        _band(ax, t, torso, "torso pitch")
        _band(ax, t, shoulder, "shoulder - pi/2")
        ax.set_title(f"after {n} training steps", fontsize=9)
        valid = np.asarray(trace.alive) > 0
        section[str(n)] = {
            "runs_that_got_there": int(reached[:, k].sum()),
            "greedy_time_balanced_s": round(float(np.asarray(trace.end_step).mean() * dt), 3),
            "forward_action_fraction": round(float((np.asarray(trace.actions) == 1)[valid].mean()), 3)}
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("nao DQN networks during training, eps0 = 1 (paper Fig. 8)")
    save_figure(fig, os.path.join(out_dir, "nao_dqn_snapshots.png"))
    return section


def dqn_section(g: Any, out_dir: str) -> dict[str, Any]:
    """The default-sole group: per-setting summaries, Figures 6, 7, 9 and 8."""
    names = list(dict.fromkeys(g.labels))
    payload: dict[str, Any] = {"dqn": {n: group_summary(g, n) for n in names},
                               "dqn_seconds": round(g.seconds, 1)}
    _training_curves(g, names, out_dir)
    if PAPER_ROW in names:
        torso, shoulder = _masked(g.greedy, _rows(g.labels, PAPER_ROW))
        _trace_figure(os.path.join(out_dir, "nao_dqn_trace.png"),
                      np.arange(torso.shape[1]) * g.env.dt, torso, shoulder,
                      f"nao DQN final networks (eps0 = 1), {torso.shape[0]} rollouts (paper Fig. 7)")
        if g.snapshots is not None:
            payload["snapshots"] = _snapshot_section(g, out_dir)
    return payload


DQN_CLAIMS = (
    Claim("training episodes under 5 s", "most (Fig. 6)",
          lambda r: r["episodes_under_5s_fraction"], lambda f: f > 0.5),
    Claim("time balanced while training (s)", "mostly under 4 s (Fig. 6)",
          lambda r: r["time_balanced_mean_s"], lambda f: None),
    Claim("200-action executions that recover from a pole or stay off it",
          "recovers repeatedly (Fig. 7)",
          lambda r: r["execution_recovered_or_off_fraction"], lambda f: f > 0.5),
    Claim("greedy actions moving the arms forward", "a forward bias (Figs. 7, 8)",
          lambda r: r["forward_action_fraction"], lambda f: f > 0.5),
)
ADHOC_CLAIMS = (
    Claim("executions growing for 5 s or more before the first pole contact",
          "an oscillation that grows, then a fall (Fig. 5)",
          lambda r: r["execution_grows_fraction"], lambda f: f > 0.5),
    Claim("first pole contact (median s)", "within the 15.7 s execution (Fig. 5)",
          lambda r: r["execution_first_contact_median_s"], lambda f: f <= 15.7),
)


def dqn_readings_section(result: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """Every DQN reading's summary, its readings x claims table and a comparison figure."""
    rows = {r.name: group_summary(result["by_reading"][r.name], r.name)
            for r in result["readings"]}
    readings.write(out_dir, result["readings"], DQN_CLAIMS, rows, stem="nao_dqn_readings")
    _comparison_figure("reading", rows, out_dir)
    return rows


def adhoc_readings_section(sweep: dict[str, dict[str, Any]], out_dir: str) -> None:
    """The ad-hoc sweep (sole x scaling) as a readings x claims table."""
    found = [(f"{sole}, {lab}", metrics) for sole, by in sweep.items()
             for lab, metrics in by.items()]
    listed = [Reading(name, {}, "angle_range: torso pitch mapped onto the arms' 30 degrees "
                      "(the paper leaves the scaling open)") for name, _ in found]
    readings.write(out_dir, listed, ADHOC_CLAIMS, dict(found), stem="nao_adhoc_readings")


def _comparison_figure(what: str, table: dict[str, Any], out_dir: str) -> None:
    names = list(table)
    fig, axes = pyplot().subplots(1, 2, figsize=(12, 1.5 + 0.32 * len(names)))
    y = np.arange(len(names))
    axes[0].barh(y, [table[n]["time_balanced_mean_s"] for n in names], label="training episodes")
    axes[0].barh(y + 0.35, [table[n]["greedy_time_balanced_s"] for n in names], height=0.35,
                 label="final net, greedy (max 17.2 s)")
    axes[0].set_yticks(y, names, fontsize=8)
    axes[0].set_xlabel("time balanced (s)")
    axes[0].legend(fontsize=8)
    axes[1].barh(y, [table[n]["forward_action_fraction"] for n in names])
    axes[1].axvline(0.5, color="k", lw=0.8)
    axes[1].set_yticks(y, [""] * len(names))
    axes[1].set_xlabel("greedy actions that move the arms forward (fraction)")
    fig.suptitle(f"nao DQN by {what}")
    save_figure(fig, os.path.join(out_dir, f"nao_{what}s.png"))
    write_csv(os.path.join(out_dir, f"nao_{what}s.csv"),
              [{what: n} | {k: v for k, v in table[n].items() if not isinstance(v, list)}
               for n in names])


def write(result: dict[str, Any], out_dir: str, timings: dict[str, float]) -> dict[str, Any]:
    """Write every table and figure the result holds; returns the JSON payload."""
    os.makedirs(out_dir, exist_ok=True)
    payload: dict[str, Any] = {"settings": result["settings"], "timings_s": timings,
                               "chosen_sole": result["chosen_sole"],
                               "passive": passive_section(result["passive"], result["chosen_sole"],
                                                          out_dir)}
    if "adhoc" in result:
        payload["adhoc"] = adhoc_section(result["adhoc"], out_dir)
    if "adhoc_sweep" in result:
        payload["adhoc_sweep"] = adhoc_sweep_section(result["adhoc_sweep"], out_dir)
    if "adhoc_sweep" in payload:
        adhoc_readings_section(payload["adhoc_sweep"], out_dir)
    if "main" in result:
        payload |= dqn_section(result["main"], out_dir)
        payload["readings"] = dqn_readings_section(result, out_dir)
    write_json(os.path.join(out_dir, "nao_study.json"), payload)
    return payload


def summary(payload: dict[str, Any]) -> str:
    """The payload's sections as printed lines."""
    lines = []
    for section in ("passive", "adhoc", "adhoc_sweep", "dqn", "snapshots", "readings"):
        if section in payload:
            lines.append(f"== {section}")
            lines += [f"  {name}: {row}" for name, row in payload[section].items()]
    return "\n".join(lines)
