"""Numbers and figures of the `nao` study: JSON + CSV tables and the paper's Figures 5-9
(plus the sole and DQN-variant comparisons), each file written atomically."""
from __future__ import annotations

import io
import os
import warnings
from typing import Any

import numpy as np

from mjxbal.envs.nao import ARMS_DOWN
from mjxbal.sweep.output import atomic_write, write_csv, write_json


def _rows(labels: list[str], name: str) -> np.ndarray:
    return np.array([i for i, lab in enumerate(labels) if lab == name])


def _greedy_metrics(greedy: Any, rows: np.ndarray, dt: float, steps: int) -> dict[str, float]:
    obs = np.asarray(greedy.obs)[rows]              # (runs, starts, T, 3)
    actions = np.asarray(greedy.actions)[rows]      # (runs, starts, T)
    end = np.asarray(greedy.end_step)[rows]
    failed = np.asarray(greedy.failed)[rows] > 0
    valid = actions >= 0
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
    rows = _rows(group.labels, name)
    dt = group.env.config.control_dt
    lengths = np.asarray(group.runs.episode_lengths, float)[rows] * dt
    done = np.asarray(group.runs.episodes_done)[rows]
    steps = int(np.asarray(group.runs.env_steps)[rows].sum())
    out = {
        "runs": len(rows), "episodes_done_min": int(done.min()),
        "time_balanced_mean_s": round(float(lengths.mean()), 3),
        "time_balanced_std_over_runs_s": round(float(lengths.mean(1).std()), 3),
        "first_10_episodes_s": round(float(lengths[:, :10].mean()), 3),
        "last_20_episodes_s": round(float(lengths[:, -20:].mean()), 3),
        "episodes_under_5s_fraction": round(float((lengths < 5.0).mean()), 3),
        "longest_episode_s": round(float(lengths.max()), 2),
        "env_steps": steps,
    }
    return out | _greedy_metrics(group.greedy, rows, dt, np.asarray(group.greedy.obs).shape[-2])


def _save(fig: Any, path: str) -> None:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write(path, buf.getvalue())


def _band(ax: Any, t: np.ndarray, values: np.ndarray, label: str, color: str | None = None) -> None:
    """Mean +- std over axis 0 (NaN-aware: fallen runs leave the average)."""
    with warnings.catch_warnings():  # all-NaN columns (every run down) stay NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        mean, std = np.nanmean(values, 0), np.nanstd(values, 0)
    line, = ax.plot(t, mean, label=label, color=color)
    ax.fill_between(t, mean - std, mean + std, alpha=0.25, color=line.get_color())


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def write(result: dict[str, Any], out_dir: str, timings: dict[str, float]) -> dict[str, Any]:
    """Write every table and figure the result holds; returns the JSON payload."""
    os.makedirs(out_dir, exist_ok=True)
    plt = _plt()
    payload: dict[str, Any] = {"settings": result["settings"], "timings_s": timings}

    if "adhoc" in result:
        tr = result["adhoc"]
        dt = 0.0516
        payload["adhoc"] = {}
        for policy, trace in tr.items():
            end = np.asarray(trace.end_step) * dt
            payload["adhoc"][policy] = {
                "runs": int(end.size), "fell_fraction": round(float(np.asarray(trace.failed).mean()), 3),
                "time_to_fall_mean_s": round(float(end.mean()), 3),
                "time_to_fall_min_max_s": [round(float(end.min()), 3), round(float(end.max()), 3)]}
        obs = np.asarray(tr["adhoc"].obs)
        t = np.arange(1, obs.shape[1] + 1) * dt
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            amp = np.nanmax(np.abs(obs[..., 0]), axis=0)
        payload["adhoc"]["adhoc"]["torso_amplitude_per_second"] = [
            round(float(np.nanmax(amp[i:i + 19])), 3) for i in range(0, min(len(amp), 60), 19)
            if np.isfinite(amp[i:i + 19]).any()]
        fig, ax = plt.subplots(figsize=(8, 4))
        _band(ax, t, obs[..., 0], "torso pitch (rad)")
        _band(ax, t, obs[..., 2] - ARMS_DOWN, "shoulder - pi/2 (rad)")
        ax.set_xlabel("time (s)")
        ax.set_title(f"nao ad-hoc controller (Algorithm 1), {obs.shape[0]} runs, mean +- std "
                     "of the runs still up (paper Fig. 5)")
        ax.legend()
        _save(fig, os.path.join(out_dir, "nao_adhoc_trace.png"))

    if "main" in result:
        g = result["main"]
        dt = g.env.config.control_dt
        names = list(dict.fromkeys(g.labels))
        payload["dqn"] = {n: group_summary(g, n) for n in names}
        payload["dqn_seconds"] = round(g.seconds, 1)
        eps_names = [n for n in names if n.startswith("eps0=")]
        curves = []
        for n in names:
            lengths = np.asarray(g.runs.episode_lengths, float)[_rows(g.labels, n)] * dt
            for ep in range(lengths.shape[1]):
                curves.append({"group": n, "episode": ep, "mean_s": round(float(lengths[:, ep].mean()), 4),
                               "std_s": round(float(lengths[:, ep].std()), 4)})
        write_csv(os.path.join(out_dir, "nao_dqn_time_balanced.csv"), curves)
        if eps_names:
            ep = np.arange(1, np.asarray(g.runs.episode_lengths).shape[1] + 1)
            fig, ax = plt.subplots(figsize=(8, 4))
            rows = _rows(g.labels, "eps0=1.0")
            _band(ax, ep, np.asarray(g.runs.episode_lengths, float)[rows] * dt, "eps0 = 1.0")
            ax.set_xlabel("episode")
            ax.set_ylabel("time balanced (s)")
            ax.set_title(f"nao DQN while training, {len(rows)} runs, mean +- std (paper Fig. 6)")
            _save(fig, os.path.join(out_dir, "nao_dqn_training.png"))
            fig, ax = plt.subplots(figsize=(8, 4))
            for n in eps_names:
                lengths = np.asarray(g.runs.episode_lengths, float)[_rows(g.labels, n)] * dt
                k = 5  # moving average over 5 episodes, for legibility
                smooth = np.convolve(lengths.mean(0), np.ones(k) / k, mode="valid")
                ax.plot(ep[k - 1:], smooth, label=f"{n} (mean {lengths.mean():.2f} s)")
            ax.set_xlabel("episode")
            ax.set_ylabel("time balanced (s), 5-episode average")
            ax.set_title("nao DQN: initial exploration rate compared (paper Fig. 9)")
            ax.legend()
            _save(fig, os.path.join(out_dir, "nao_eps0.png"))
            # Figure 7: the final networks of the eps0 = 1 runs
            obs = np.asarray(g.greedy.obs)[rows]
            obs = obs.reshape((-1,) + obs.shape[2:])
            act = np.asarray(g.greedy.actions)[rows].reshape(obs.shape[:2])
            torso = np.where(act >= 0, obs[..., 0], np.nan)
            shoulder = np.where(act >= 0, obs[..., 2] - ARMS_DOWN, np.nan)
            t = np.arange(obs.shape[1]) * dt
            fig, ax = plt.subplots(figsize=(8, 4))
            _band(ax, t, torso, "torso pitch (rad)")
            _band(ax, t, shoulder, "shoulder - pi/2 (rad)")
            ax.set_xlabel("time (s)")
            ax.set_title(f"nao DQN final networks (eps0 = 1), {obs.shape[0]} rollouts (paper Fig. 7)")
            ax.legend()
            _save(fig, os.path.join(out_dir, "nao_dqn_trace.png"))
        if g.snapshots is not None and eps_names:
            rows = _rows(g.labels, "eps0=1.0")
            steps = g.runs.snapshot_steps
            reached = np.asarray(g.runs.snapshot_reached)[rows]
            rows = np.arange(len(rows))  # snapshot traces hold the eps0 = 1 rows only
            fig, axes = plt.subplots(len(steps), 1, figsize=(8, 2.2 * len(steps)), sharex=True)
            payload["snapshots"] = {}
            for k, (ax, n) in enumerate(zip(np.atleast_1d(axes), steps, strict=True)):
                obs = np.asarray(g.snapshots.obs)[rows, k]
                act = np.asarray(g.snapshots.actions)[rows, k]
                end = np.asarray(g.snapshots.end_step)[rows, k]
                obs = obs.reshape((-1,) + obs.shape[2:])
                act = act.reshape(obs.shape[:2])
                t = np.arange(obs.shape[1]) * dt
                _band(ax, t, np.where(act >= 0, obs[..., 0], np.nan), "torso pitch")
                _band(ax, t, np.where(act >= 0, obs[..., 2] - ARMS_DOWN, np.nan), "shoulder - pi/2")
                ax.set_title(f"after {n} training steps", fontsize=9)
                valid = act >= 0
                payload["snapshots"][str(n)] = {
                    "runs_that_got_there": int(reached[:, k].sum()),
                    "greedy_time_balanced_s": round(float(end.mean() * dt), 3),
                    "forward_action_fraction": round(float((act == 1)[valid].mean()), 3)}
            np.atleast_1d(axes)[0].legend(fontsize=8)
            np.atleast_1d(axes)[-1].set_xlabel("time (s)")
            fig.suptitle("nao DQN networks during training, eps0 = 1 (paper Fig. 8)")
            _save(fig, os.path.join(out_dir, "nao_dqn_snapshots.png"))

    comparisons: dict[str, dict[str, Any]] = {}
    if "soles" in result:
        payload["soles"] = {}
        for name, grp in result["soles"].items():
            payload["soles"][name] = group_summary(grp, name)
        if "main" in result and "eps0=1.0" in result["main"].labels:
            first = next(iter(result["passive_backward_fraction"]))
            payload["soles"][first] = group_summary(result["main"], "eps0=1.0")
        for name in payload["soles"]:
            payload["soles"][name]["passive_fall_backward_fraction"] = \
                result["passive_backward_fraction"][name]
        comparisons["sole"] = payload["soles"]
    if "gyro" in result or ("main" in result and any(not n.startswith("eps0")
                                                     for n in result["main"].labels)):
        payload["variants"] = {}
        if "main" in result:
            for n in dict.fromkeys(result["main"].labels):
                if not n.startswith("eps0=") or n == "eps0=1.0":
                    payload["variants"][n if n != "eps0=1.0" else "paper recipe"] = \
                        group_summary(result["main"], n)
        if "gyro" in result:
            n = result["gyro"].labels[0]
            payload["variants"][n] = group_summary(result["gyro"], n)
        comparisons["variant"] = payload["variants"]
    for what, table in comparisons.items():
        names = list(table)
        fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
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
        fig.suptitle(f"nao DQN by {what}, eps0 = 1")
        _save(fig, os.path.join(out_dir, f"nao_{what}s.png"))
        write_csv(os.path.join(out_dir, f"nao_{what}s.csv"),
                  [{what: n} | {k: v for k, v in table[n].items() if not isinstance(v, list)}
                   for n in names])
    write_json(os.path.join(out_dir, "nao_study.json"), payload)
    return payload
