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
from mjxbal.runner import readings
from mjxbal.runner.readings import Claim


def _rows(names: list[str], window: str) -> np.ndarray:
    return np.array([i for i, n in enumerate(names) if n == window])


def censored_quantile(episodes: np.ndarray, q: float) -> float | None:
    """The q-quantile of episodes-to-learned over all runs, a run that never learned
    counted as learning after the budget (censored): None where fewer than a q share of
    the runs learned (the survival curve never falls to 1 - q)."""
    if episodes.size == 0:
        return None
    ranked = np.sort(np.where(episodes >= 0, episodes, np.inf))
    value = ranked[max(int(np.ceil(q * ranked.size)) - 1, 0)]
    return float(value) if np.isfinite(value) else None


def last_strikes(h: dict[str, Any], rows: np.ndarray, count: int) -> tuple[np.ndarray, ...]:
    """(velocity, in window) of each run's last `count` episodes that reached the nail."""
    e, v_all, out_v, out_ok = h["episodes"], h["episodes"].values["arrival_velocity"], [], []
    for r in rows:
        done = int(h["episodes_done"][r])
        reached = np.flatnonzero(e.values["reached"][r, :done] > 0)[-count:]
        out_v.append(v_all[r, reached])
        out_ok.append(e.success[r, reached] > 0)
    return np.concatenate(out_v), np.concatenate(out_ok)


def learned_summary(h: dict[str, Any], window: str, streak: int) -> dict[str, Any]:
    """Episodes until learned over the window's runs (both counts: the first and the
    last episode of the run of `streak` in-window strikes, never-learned runs censored),
    and where the last strikes ended up in the window."""
    rows = _rows(h["windows"], window)
    end = h["learned_at"][rows]
    start = np.where(end >= 0, end - streak + 1, -1)
    low, high = WINDOWS[window]
    v, ok = last_strikes(h, rows, streak)
    slow = ok & (v > (low + high) / 2)  # the half of the window nearer zero: less energy
    e = h["episodes"]
    reached = e.values["reached"][rows] > 0
    q = lambda a, p: censored_quantile(a, p)  # noqa: E731
    return {"runs": int(rows.size), "learned_fraction": round(float((end >= 0).mean()), 3),
            "stable_run_start_median": q(start, 0.5),
            "stable_run_start_quartiles": [q(start, 0.25), q(start, 0.75)],
            "learned_at_median": q(end, 0.5), "learned_at_quartiles": [q(end, 0.25), q(end, 0.75)],
            "paper_episodes": PAPER_EPISODES[window],
            "never_learned_within_budget": int((end < 0).sum()),
            "last_in_window_strikes_in_slow_half": (round(float(slow.sum() / ok.sum()), 3)
                                                    if ok.any() else None),
            "last_in_window_velocity_median": (round(float(np.median(v[ok])), 3)
                                               if ok.any() else None),
            "last_strikes_velocity_median": round(float(np.median(v)), 3) if v.size else None,
            "last_strikes_in_window_fraction": round(float(ok.mean()), 3) if v.size else None,
            "episodes_reached_target_fraction": round(float(
                reached.sum() / max(h["episodes_done"][rows].sum(), 1)), 3),
            "state_changes_per_strike_median": (float(np.median(
                e.values["state_changes"][rows][reached])) if reached.any() else None),
            "energy_term_median": (round(float(np.median(e.values["energy"][rows][reached])), 2)
                                   if reached.any() else None),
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
    axes[1].set_ylabel("arrival velocity (the window's)")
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
        ax.set(xlabel="energy term of the reward (eq. 2)", ylabel="arrival velocity",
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
    """The model's fit and errors, and the normal force of the learned controller under
    each reading of the reference against the posture-holding command (paper: about 5
    times larger)."""
    from mjxbal.envs.arm.whiteboard import STATE_NAMES

    settle = int(w["settle_s"] / w["control_dt"])
    mean_force = {n: float(f[settle:].mean()) for n, f in w["force"].items()}
    posture = mean_force["posture"]
    e = w["errors"]
    section = {
        "mean_normal_force_n": {n: round(v, 3) for n, v in mean_force.items()},
        "normal_force_std_n": {n: round(float(f[settle:].std()), 3) for n, f in w["force"].items()},
        "demonstrations_mean_normal_force_n": round(float(w["demo_force"][:, settle:].mean()), 3),
        "learned_over_posture": {n: (round(v / posture, 2) if posture > 1e-6 else None)
                                 for n, v in mean_force.items() if n != "posture"},
        "paper_ratio": 5.0,
        "reference_force_n": {n: round(float(r["x_ref"][-1]), 3)
                              for n, r in w["references"].items()},
        "fit_loss_first_last": [round(float(w["losses"][:10].mean()), 4),
                                round(float(w["losses"][-10:].mean()), 4)],
        "model_error_over_state_std": {
            n: {"one_step": round(float(a / s_), 4), f"{e['horizon_steps']}_steps": round(float(b / s_), 4)}
            for n, a, b, s_ in zip(STATE_NAMES, e["one_step_rms"], e["multi_step_rms"],
                                   e["state_std"], strict=True)},
        "nonfinite": w["nonfinite"]}
    whiteboard_figure(w, mean_force, out_dir)
    return section


def whiteboard_figure(w: dict[str, Any], mean_force: dict[str, float], out_dir: str) -> None:
    """Normal force over time per controller, and the model's errors per state."""
    from mjxbal.envs.arm.whiteboard import STATE_NAMES

    e = w["errors"]
    fig, axes = pyplot().subplots(1, 2, figsize=(13, 4.5))
    t = np.arange(len(w["force"]["posture"])) * w["control_dt"]
    for name, f in w["force"].items():
        axes[0].plot(t, f, label=f"{name} (mean {mean_force[name]:.2f} N)")
    axes[0].plot(t, w["demo_force"][0, :len(t)], alpha=0.5, label="a demonstration")
    axes[0].set(xlabel="time (s)", ylabel="normal force on the board (N)",
                title="erasing: learned model + gradient control, per reference, vs posture")
    axes[0].legend(fontsize=7)
    x = np.arange(len(STATE_NAMES))
    axes[1].bar(x - 0.2, e["one_step_rms"] / e["state_std"], 0.4, label="one step")
    axes[1].bar(x + 0.2, e["multi_step_rms"] / e["state_std"], 0.4,
                label=f"{e['horizon_steps']} steps open loop")
    axes[1].set_xticks(x, STATE_NAMES, rotation=60, fontsize=7)
    axes[1].set(ylabel="RMS error / state std", title="LSTM dynamics model, held-out demos")
    axes[1].legend(fontsize=8)
    save_figure(fig, os.path.join(out_dir, "arm_whiteboard.png"))


def survival_figure(hammer: dict[str, dict[str, Any]], streak: int, out_dir: str) -> None:
    """Runs not yet stable against episode, per reading and window: the censored curve
    the medians are read from (its start of the stable run)."""
    fig, axes = pyplot().subplots(1, len(WINDOWS), figsize=(12, 4.5), sharey=True)
    for ax, window in zip(axes, WINDOWS, strict=True):
        for name, h in hammer.items():
            end = h["learned_at"][_rows(h["windows"], window)]
            start = np.sort(end[end >= 0] - streak + 1)
            n = max(end.size, 1)
            x = np.concatenate([[0], start, [len(h["episodes"].reward[0])]])
            y = np.concatenate([[1.0], 1.0 - np.arange(1, start.size + 1) / n,
                                [1.0 - start.size / n]])
            ax.step(x, y, where="post", label=name, lw=2.5 if name == "faithful" else 1.2)
        ax.axvline(PAPER_EPISODES[window], color="k", ls=":", label="paper")
        ax.set(xlabel="episode the stable run starts", title=f"window {window}")
    axes[0].set_ylabel("runs not yet stable")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="lower center", ncol=5)
    fig.subplots_adjust(bottom=0.28)
    fig.suptitle("arm hammering: survival of episodes-to-learned per reading "
                 "(never-learned runs censored at the budget)", fontsize=9)
    save_figure(fig, os.path.join(out_dir, "arm_hammer_survival.png"))


def _figure(window: int, key: str) -> Any:
    names = list(WINDOWS)
    return lambda r: r[names[window]][key]


def _at_most(limit: float) -> Any:
    return lambda f: False if f is None else f <= limit


def _above(limit: float) -> Any:
    return lambda f: False if f is None else f > limit


def _slower(r: dict[str, Any]) -> float | None:
    first, second = (r[w]["stable_run_start_median"] for w in WINDOWS)
    return None if first is None or second is None else second - first


HAMMER_CLAIMS = (
    Claim("window 1: median episode the stable run starts", "about 110 (Fig. 6a)",
          _figure(0, "stable_run_start_median"), _at_most(200)),
    Claim("window 1: runs learned in the budget", "learned", _figure(0, "learned_fraction"),
          lambda f: f >= 0.9),
    Claim("window 2 minus window 1 (median start)", "slower: about 600 (Fig. 6c)", _slower,
          _above(0)),
    Claim("window 2: runs learned in the budget", "learned", _figure(1, "learned_fraction"),
          lambda f: f >= 0.6),
    Claim("window 1: last in-window strikes in the slow half", "converged to the slow end "
          "(Fig. 6b)", _figure(0, "last_in_window_strikes_in_slow_half"), _above(0.6)),
    Claim("window 2: last in-window strikes in the slow half", "low energy (Fig. 6d)",
          _figure(1, "last_in_window_strikes_in_slow_half"), _above(0.6)),
)


def hammer_section(result: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """Each reading's summaries, the readings x claims table, and the faithful reading's
    figures (learning, energy, strike) and every reading's survival curves."""
    streak = result["settings"]["streak"]
    hammer = result["hammer"]
    summaries = {name: {w: learned_summary(h, w, streak) for w in WINDOWS}
                 for name, h in hammer.items()}
    rows = readings.write(out_dir, result["readings"], HAMMER_CLAIMS, summaries,
                          stem="arm_hammer_readings")
    write_csv(os.path.join(out_dir, "arm_hammer_runs.csv"), [
        {"reading": name, "window": w, "run": i, "learned_at": int(h["learned_at"][i]),
         "episodes_done": int(h["episodes_done"][i])}
        for name, h in hammer.items() for i, w in enumerate(h["windows"])])
    survival_figure(hammer, streak, out_dir)
    section: dict[str, Any] = {"readings": summaries, "claims": rows}
    main = hammer.get("faithful")
    if main is not None:
        learning_figure(main, out_dir)
        energy_figure(main, out_dir)
        section["strikes"] = strike_figure(main["strikes"], out_dir, main["control_dt"])
    return section


def write(result: dict[str, Any], out_dir: str, timings: dict[str, float]) -> dict[str, Any]:
    """Write every table and figure the result holds; returns the JSON payload."""
    os.makedirs(out_dir, exist_ok=True)
    payload: dict[str, Any] = {"settings": result["settings"], "timings_s": timings}
    if "hammer" in result:
        payload["hammer"] = hammer_section(result, out_dir)
    if "whiteboard" in result:
        payload["whiteboard"] = whiteboard_section(result["whiteboard"], out_dir)
    write_json(os.path.join(out_dir, "arm_study.json"), payload)
    return payload


def summary(payload: dict[str, Any]) -> str:
    lines = []
    if "hammer" in payload:
        for name, by_window in payload["hammer"]["readings"].items():
            lines.append(f"== hammer, {name}")
            lines += [f"  {w}: {row}" for w, row in by_window.items()]
        if "strikes" in payload["hammer"]:
            lines.append(f"== strikes: {payload['hammer']['strikes']}")
    if "whiteboard" in payload:
        lines.append("== whiteboard")
        lines += [f"  {name}: {row}" for name, row in payload["whiteboard"].items()]
    return "\n".join(lines)
