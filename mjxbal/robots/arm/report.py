"""Numbers and figures of the `arm` hammering study: episodes until learned per window
against the paper's, reward and arrival velocity against episode (paper Fig. 6a/c),
velocity against energy (Fig. 6b/d) and a learned strike in x-z with its torques
(Fig. 7), each file written atomically."""
from __future__ import annotations

import os
import warnings
from typing import Any

import numpy as np

from mjxbal.envs.arm.hammer import PITCH_AXIS_HEIGHT, UPPER_ARM, end_effector
from mjxbal.files import pyplot, save_figure, write_csv, write_json
from mjxbal.robots.arm.study import PAPER_EPISODES, WINDOWS


def _rows(names: list[str], window: str) -> np.ndarray:
    return np.array([i for i, n in enumerate(names) if n == window])


def learned_summary(h: dict[str, Any], window: str, streak: int) -> dict[str, Any]:
    """Episodes until learned over the window's runs, and where the strikes ended up."""
    rows = _rows(h["windows"], window)
    at = h["learned_at"][rows]
    got = at[at >= 0]
    q = (lambda p: float(np.percentile(got, p))) if got.size else (lambda p: None)
    e = h["episodes"]
    v = e.values["arrival_velocity"][rows]
    ok = e.success[rows] > 0
    low, high = WINDOWS[window]
    slow = ok & (v > (low + high) / 2)  # the half of the window nearer zero: less energy
    final = [v[k, a - streak:a] for k, a in enumerate(at) if a >= 0]  # the learned streaks
    final = np.concatenate(final) if final else np.zeros(0)
    return {"runs": int(rows.size), "learned_fraction": round(float(got.size / rows.size), 3),
            "episodes_until_learned_median": q(50), "quartiles": [q(25), q(75)],
            "streak_began_median": (float(np.median(got - streak)) if got.size else None),
            "paper_episodes": PAPER_EPISODES[window],
            "never_learned_within_budget": int((at < 0).sum()),
            "in_window_strikes_in_slow_half": round(float(slow.sum() / max(ok.sum(), 1)), 3),
            "learned_streak_velocity_median": (round(float(np.median(final)), 3)
                                               if final.size else None),
            "learned_streak_in_slow_half": (round(float((final > (low + high) / 2).mean()), 3)
                                            if final.size else None),
            "episodes_reached_target_fraction": round(float(
                e.values["reached"][rows].sum() / max(h["episodes_done"][rows].sum(), 1)), 3),
            "dropped_visits": int(h["dropped_visits"][rows].sum()), "streak": streak}


def _band(ax: Any, values: np.ndarray, label: str) -> None:
    """Median and quartiles over runs (NaN-aware: runs that stopped leave it)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        lo, mid, hi = np.nanpercentile(values, [25, 50, 75], axis=0)
    x = np.arange(1, values.shape[1] + 1)
    line, = ax.plot(x, mid, label=label)
    ax.fill_between(x, lo, hi, alpha=0.25, color=line.get_color())


def _per_episode(h: dict[str, Any], rows: np.ndarray, values: np.ndarray) -> np.ndarray:
    done = h["episodes_done"][rows]
    mask = np.arange(values.shape[1])[None, :] < done[:, None]
    return np.where(mask, values[rows], np.nan)


def learning_figure(h: dict[str, Any], out_dir: str) -> None:
    """Reward and arrival velocity against episode, per window (paper Fig. 6a, 6c)."""
    fig, axes = pyplot().subplots(2, 1, figsize=(8, 6), sharex=True)
    e = h["episodes"]
    for window, (low, high) in WINDOWS.items():
        rows = _rows(h["windows"], window)
        _band(axes[0], _per_episode(h, rows, e.reward), f"window {window}")
        v = np.where(e.values["reached"] > 0, e.values["arrival_velocity"], np.nan)
        _band(axes[1], _per_episode(h, rows, v), f"window {window}")
        axes[1].axhspan(low, high, alpha=0.1, color=axes[1].lines[-1].get_color())
    axes[0].set_ylabel("episode reward")
    axes[1].set_ylabel("z velocity at the nail (m/s)")
    axes[1].set_xlabel("episode")
    axes[0].legend(fontsize=8)
    axes[0].set_title("arm hammering, Monte Carlo control: median and quartiles over runs "
                      "(paper Fig. 6a, 6c)", fontsize=9)
    save_figure(fig, os.path.join(out_dir, "arm_hammer_learning.png"))


def energy_figure(h: dict[str, Any], out_dir: str) -> None:
    """Arrival velocity against energy of every strike that reached the nail, coloured by
    episode (paper Fig. 6b, 6d)."""
    e = h["episodes"]
    fig, axes = pyplot().subplots(1, 2, figsize=(11, 4))
    for ax, (window, (low, high)) in zip(axes, WINDOWS.items(), strict=True):
        rows = _rows(h["windows"], window)
        reached = _per_episode(h, rows, e.values["reached"]) > 0
        ep = np.broadcast_to(np.arange(reached.shape[1]), reached.shape)[reached]
        sc = ax.scatter(e.values["energy"][rows][reached], e.values["arrival_velocity"][rows][reached],
                        c=ep, s=3, cmap="viridis")
        ax.axhspan(low, high, alpha=0.15, color="g")
        ax.set(xlabel="energy term E (J, summed)", ylabel="z velocity at the nail (m/s)",
               title=f"window {window}")
        fig.colorbar(sc, ax=ax, label="episode")
    fig.suptitle("arm hammering: velocity against energy (paper Fig. 6b, 6d)", fontsize=9)
    save_figure(fig, os.path.join(out_dir, "arm_hammer_energy.png"))


def strike_figure(strikes: dict[str, Any], out_dir: str, dt: float) -> dict[str, Any]:
    """A learned greedy strike per window in x-z, coloured by motor torque (paper Fig. 7)."""
    fig, axes = pyplot().subplots(1, len(strikes), figsize=(6 * len(strikes), 5), squeeze=False)
    summary = {}
    for ax, (window, st) in zip(axes[0], strikes.items(), strict=True):
        trace, torques = st["trace"], st["torques"]
        alive = np.asarray(trace.alive) > 0
        q = np.asarray(trace.obs)[alive]
        ee = end_effector(q)
        elbow = np.stack([UPPER_ARM * np.cos(q[:, 0]),
                          PITCH_AXIS_HEIGHT + UPPER_ARM * np.sin(q[:, 0])], axis=1)
        t2, t1 = torques[alive, 1], torques[alive, 0]
        ax.scatter(ee[:, 0], ee[:, 1], c=t2, cmap="coolwarm", s=12, label="end effector (motor 2 torque)")
        ax.scatter(elbow[:, 0], elbow[:, 1], c=t1, cmap="PiYG", s=12, label="elbow (motor 1 torque)")
        ax.set(xlabel="x (m)", ylabel="z (m)", aspect="equal", title=f"window {window}")
        ax.legend(fontsize=7, loc="lower right")
        summary[window] = {"run": int(st["row"]), "learned": st["learned"],
                           "steps": int(alive.sum()),
                           "seconds": round(float(alive.sum() * dt), 3),
                           "arrival_velocity": round(float(trace.metrics["arrival_velocity"]), 3),
                           "motor1_on_fraction": round(float((t1 > 0).mean()), 3),
                           "motor2_on_fraction": round(float((t2 > 0).mean()), 3)}
    fig.suptitle("arm: a learned strike from (0.1, 0.5) to the nail (paper Fig. 7); colour: "
                 "motor off (blue, purple) or on (red, green)", fontsize=9)
    save_figure(fig, os.path.join(out_dir, "arm_hammer_strike.png"))
    return summary


def whiteboard_section(w: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """The model's fit and errors, and the normal force of the learned controller
    against the posture-holding command (paper: about 5 times larger)."""
    from mjxbal.envs.arm.whiteboard import STATE_NAMES

    settle = int(0.5 / w["control_dt"])  # leave out the first half second: the approach
    mean_force = {n: float(f[settle:].mean()) for n, f in w["force"].items()}
    mean_force["demonstrations"] = float(w["demo_force"][:, settle:].mean())
    e = w["errors"]
    section = {
        "mean_normal_force_n": {n: round(v, 3) for n, v in mean_force.items()},
        "learned_over_posture": (round(mean_force["learned"] / mean_force["posture"], 2)
                                 if mean_force["posture"] > 1e-6 else None),
        "paper_ratio": 5.0, "force_reference_n": round(w["x_ref_force"], 3),
        "fit_loss_first_last": [round(float(w["losses"][:10].mean()), 4),
                                round(float(w["losses"][-10:].mean()), 4)],
        "model_error_over_state_std": {
            n: {"one_step": round(float(a / s_), 4), f"{e['horizon_steps']}_steps": round(float(b / s_), 4)}
            for n, a, b, s_ in zip(STATE_NAMES, e["one_step_rms"], e["multi_step_rms"],
                                   e["state_std"], strict=True)},
        "nonfinite": w["nonfinite"]}
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    t = np.arange(len(w["force"]["learned"])) * w["control_dt"]
    for name, f in w["force"].items():
        axes[0].plot(t, f, label=f"{name} (mean {mean_force[name]:.2f} N)")
    axes[0].plot(t, w["demo_force"][0, :len(t)], alpha=0.5, label="a demonstration")
    axes[0].set(xlabel="time (s)", ylabel="normal force on the board (N)",
                title="erasing: learned model + gradient control vs posture holding")
    axes[0].legend(fontsize=8)
    x = np.arange(len(STATE_NAMES))
    axes[1].bar(x - 0.2, e["one_step_rms"] / e["state_std"], 0.4, label="one step")
    axes[1].bar(x + 0.2, e["multi_step_rms"] / e["state_std"], 0.4,
                label=f"{e['horizon_steps']} steps open loop")
    axes[1].set_xticks(x, STATE_NAMES, rotation=60, fontsize=7)
    axes[1].set(ylabel="RMS error / state std", title="LSTM dynamics model, held-out demos")
    axes[1].legend(fontsize=8)
    save_figure(fig, os.path.join(out_dir, "arm_whiteboard.png"))
    return section


def write(result: dict[str, Any], out_dir: str, timings: dict[str, float]) -> dict[str, Any]:
    """Write every table and figure the result holds; returns the JSON payload."""
    os.makedirs(out_dir, exist_ok=True)
    payload: dict[str, Any] = {"settings": result["settings"], "timings_s": timings}
    if "hammer" in result:
        h = result["hammer"]
        streak = result["settings"]["streak"]
        payload["hammer"] = {w: learned_summary(h, w, streak) for w in WINDOWS}
        write_csv(os.path.join(out_dir, "arm_hammer_runs.csv"), [
            {"window": w, "run": i, "learned_at": int(h["learned_at"][i]),
             "episodes_done": int(h["episodes_done"][i])} for i, w in enumerate(h["windows"])])
        learning_figure(h, out_dir)
        energy_figure(h, out_dir)
        if h["strikes"]:
            payload["strikes"] = strike_figure(h["strikes"], out_dir, h["control_dt"])
    if "whiteboard" in result:
        payload["whiteboard"] = whiteboard_section(result["whiteboard"], out_dir)
    write_json(os.path.join(out_dir, "arm_study.json"), payload)
    return payload


def summary(payload: dict[str, Any]) -> str:
    lines = []
    for section in ("hammer", "strikes", "whiteboard"):
        if section in payload:
            lines.append(f"== {section}")
            lines += [f"  {name}: {row}" for name, row in payload[section].items()]
    return "\n".join(lines)
