"""Numbers and figures of the `darwin` study, claim by claim against the paper: steps
to the goal per trial (Fig. 4), the offset following a tilting board (Fig. 6) and the
largest inclination held, and ramp walking per slope, gait alone against gait + RL;
each file written atomically."""
from __future__ import annotations

import os
from typing import Any

import numpy as np

from mjxbal.envs.darwin.env import READINGS
from mjxbal.files import pyplot, save_figure, write_csv, write_json
from mjxbal.robots.darwin import learning
from mjxbal.robots.darwin.study import (
    BOARD_RATE,
    BOARD_TIME,
    FOLLOW_AMP,
    FOLLOW_PERIOD,
    FOLLOW_TIME,
    DarwinStudy,
)

OFTEN = 10  # visits after which a state's greedy action counts as learned



def _curve(lengths: np.ndarray) -> dict[str, list[float]]:
    """Mean and quartiles over learners, per trial."""
    q25, q75 = np.percentile(lengths, [25, 75], axis=0)
    return {"mean": lengths.mean(0).round(2).tolist(), "q25": q25.round(2).tolist(),
            "q75": q75.round(2).tolist()}


def learning_section(r: DarwinStudy, out_dir: str) -> dict[str, Any]:
    """Fig. 4: steps to upright per trial (hips, then the ankles' trials after them)."""
    lr = r.learning
    hips, ankles = lr.hip_lengths, lr.ankle_lengths
    fig, ax = pyplot().subplots(figsize=(8, 4))
    phases = [("hips (feet welded)", hips, 0)]
    if ankles is not None:
        phases.append(("ankles, after the transfer", ankles, hips.shape[1]))
    for label, lengths, start in phases:
        c = _curve(lengths)
        x = np.arange(start + 1, start + lengths.shape[1] + 1)
        line, = ax.plot(x, c["mean"], label=f"{label}: mean")
        ax.fill_between(x, c["q25"], c["q75"], alpha=0.25, color=line.get_color())
    ax.axhline(r.optimal_steps, color="k", ls=":", label="fewest steps (mean)")
    ax.set_xlabel("trial")
    ax.set_ylabel("steps to reach upright")
    ax.set_title(f"darwin: learning to stand upright, {hips.shape[0]} learners "
                 "(band: quartiles)")
    ax.legend(fontsize=8)
    save_figure(fig, os.path.join(out_dir, "learning.png"))
    rows = [{"trial": i + 1, "phase": "hips", **{k: v[i] for k, v in _curve(hips).items()}}
            for i in range(hips.shape[1])]
    if ankles is not None:
        rows += [{"trial": hips.shape[1] + i + 1, "phase": "ankles",
                  **{k: v[i] for k, v in _curve(ankles).items()}}
                 for i in range(ankles.shape[1])]
    write_csv(os.path.join(out_dir, "learning.csv"), rows)
    k = min(5, hips.shape[1])
    visited = lr.visits > 0
    often = (lr.visits >= OFTEN) & learning.inner_states()[None, :]
    return {"learners": int(hips.shape[0]), "trials": int(hips.shape[1]),
            "first_trials_mean_steps": round(float(hips[:, :k].mean()), 2),
            "last_trials_mean_steps": round(float(hips[:, -k:].mean()), 2),
            "optimal_mean_steps": r.optimal_steps,
            "hip_trials_reached_upright": round(float(lr.hip_reached.mean()), 4),
            "ankle_first_trials_mean_steps": (round(float(ankles[:, :k].mean()), 2)
                                              if ankles is not None else None),
            "ankle_trials_reached_upright": (round(float(lr.ankle_reached.mean()), 4)
                                             if ankles is not None else None),
            "tables_pointing_upright_in_every_visited_state": int(
                learning.points_upright(lr.tables, visited).sum()),
            "visited_states_pointing_upright": round(learning.pointing_share(
                lr.tables, visited), 4),
            f"tables_pointing_upright_in_every_inner_state_visited_{OFTEN}_times": int(
                learning.points_upright(lr.tables, often).sum()),
            f"inner_states_visited_{OFTEN}_times_pointing_upright": round(
                learning.pointing_share(lr.tables, often), 4),
            "wrong_states_deg": learning.wrong_states(lr.tables, visited)}


def board_section(r: DarwinStudy, out_dir: str) -> dict[str, Any]:
    """Fig. 6 (the offset and the ankle servo against the board's angle, one learner)
    and the inclination each controller held on the steadily tilting board."""
    b = r.board
    obs, alive = b.follow.obs, b.follow.alive
    dt = b.dt
    steps = obs.shape[1]
    t = np.arange(1, steps + 1) * dt
    board_deg = np.rad2deg(FOLLOW_AMP * np.sin(2 * np.pi * t / FOLLOW_PERIOD))
    # obs[t] is the observation before action t: its ankle readings are period t - 1's
    live = alive[0] > 0                      # the steps taken before the episode ended
    shown = np.flatnonzero(live[1:]) + 1
    stance = float(learning.stance_ankle())
    ankles = -(np.rad2deg(obs[0, shown, 2:2 + READINGS].reshape(-1)) - np.rad2deg(stance))
    t_read = ((shown[:, None] - 1) * dt + (np.arange(READINGS)[None, :] + 1) * dt / READINGS
              ).reshape(-1)
    fig, ax = pyplot().subplots(figsize=(9, 4))
    ax.plot(t_read, ankles, lw=0.6,
            label="ankle pitch servo from its stance angle (measured every 10 ms)")
    ax.plot(t[shown - 1], np.rad2deg(obs[0, shown, 1]), label="pitch_offset (RL)")
    ax.plot(t, board_deg, "k--", label="the board's inclination (+ toes up)")
    if b.follow.failed[0] > 0:
        ax.axvline(b.follow.end_step[0] * dt, color="r", lw=0.8, label="fell")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("degrees")
    ax.set_title("darwin on a tilting board, stepping in place: learner 0 "
                 "(sign: + leans the body forward)")
    ax.legend(fontsize=8)
    save_figure(fig, os.path.join(out_dir, "board.png"))
    lim = b.limit
    rows = b.rows
    held = np.where(lim.failed > 0, lim.end_step * dt, 1e9)
    held_deg = np.rad2deg(np.minimum(held, BOARD_TIME) * BOARD_RATE)
    rl, sign = rows.use_rl, rows.sign
    follow_err = (np.rad2deg(obs[0, 1:, 1]) - board_deg[:-1])[live[1:]]
    pick = lambda m: held_deg[m].round(2).tolist()  # noqa: E731
    return {"follow_fell": {"rl_learners": int((b.follow.failed[:-1] > 0).sum()),
                            "of": int(obs.shape[0] - 1),
                            "gait_alone": bool(b.follow.failed[-1] > 0)},
            "follow_offset_minus_board_rms_deg": round(float(np.sqrt(np.mean(
                follow_err ** 2))), 3) if follow_err.size else None,
            "follow_time_s": FOLLOW_TIME,
            "held_toes_up_deg": {"rl": pick(rl & (sign > 0)), "gait_alone": pick(~rl & (sign > 0))},
            "held_toes_down_deg": {"rl": pick(rl & (sign < 0)),
                                   "gait_alone": pick(~rl & (sign < 0))},
            "held_median_deg": {"rl_up": float(np.median(held_deg[rl & (sign > 0)])),
                                "rl_down": float(np.median(held_deg[rl & (sign < 0)]))},
            "paper": "falls beyond 20 degrees"}


def ramps_section(r: DarwinStudy, out_dir: str) -> dict[str, Any]:
    """The fraction of walks that passed the course without falling, per slope,
    direction and controller."""
    g, tr = r.ramps.grid, r.ramps.trace
    finished = (tr.metrics["finished"] > 0) & (tr.failed <= 0)
    rows = []
    for d, dname in ((1.0, "up"), (-1.0, "down")):
        for rl, cname in ((False, "gait alone"), (True, "gait + RL")):
            for slope in np.unique(g.slope_deg):
                m = (g.direction == d) & (g.use_rl == rl) & (g.slope_deg == slope)
                rows.append({"slope_deg": float(slope), "direction": dname,
                             "controller": cname,
                             "finished": round(float(finished[m].mean()), 4),
                             "fell": round(float((tr.failed[m] > 0).mean()), 4),
                             "walks": int(m.sum())})
    write_csv(os.path.join(out_dir, "ramps.csv"), rows)
    fig, ax = pyplot().subplots(figsize=(8, 4))
    for dname, ls in (("up", "-"), ("down", "--")):
        for cname in ("gait alone", "gait + RL"):
            sel = [x for x in rows if x["direction"] == dname and x["controller"] == cname]
            ax.plot([x["slope_deg"] for x in sel], [x["finished"] for x in sel], ls,
                    marker="o", label=f"{dname}, {cname}")
    ax.set_xlabel("ramp slope (degrees)")
    ax.set_ylabel("fraction that walked the course")
    ax.set_ylim(-0.05, 1.05)
    ax.set_title("darwin walking onto ramps")
    ax.legend(fontsize=8)
    save_figure(fig, os.path.join(out_dir, "ramps.png"))
    return {"rows": rows}


def write(result: DarwinStudy, out_dir: str, timings: dict[str, float]) -> dict[str, Any]:
    """learning.png/csv, board.png, ramps.png/csv and darwin.json."""
    payload: dict[str, Any] = {"robot": "darwin", "learning": learning_section(result, out_dir)}
    if result.board is not None:
        payload["board"] = board_section(result, out_dir)
    if result.ramps is not None:
        payload["ramps"] = ramps_section(result, out_dir)
    payload["timings"] = timings
    write_json(os.path.join(out_dir, "darwin.json"), payload)
    return payload


def _ramp_line(rows: list[dict[str, Any]], direction: str, controller: str) -> str:
    sel = [x for x in rows if x["direction"] == direction and x["controller"] == controller]
    return " ".join(f"{x['finished']:.2f}" for x in sel)


def summary(payload: dict[str, Any]) -> str:
    """The printed digest: one line per claim."""
    lr = payload["learning"]
    lines = [f"learning: {lr['learners']} learners, steps to upright {lr['first_trials_mean_steps']}"
             f" (first 5 trials) -> {lr['last_trials_mean_steps']} (last 5); fewest "
             f"{lr['optimal_mean_steps']}; ankles after transfer "
             f"{lr['ankle_first_trials_mean_steps']}"]
    if "board" in payload:
        b = payload["board"]
        lines.append(f"board: offset - board rms {b['follow_offset_minus_board_rms_deg']} deg; "
                     f"held (median) toes up {b['held_median_deg']['rl_up']:.1f} deg, toes down "
                     f"{b['held_median_deg']['rl_down']:.1f} deg; gait alone "
                     f"{b['held_toes_up_deg']['gait_alone']} / {b['held_toes_down_deg']['gait_alone']}")
    if "ramps" in payload:
        rows = payload["ramps"]["rows"]
        for d in ("up", "down"):
            for c in ("gait alone", "gait + RL"):
                lines.append(f"ramps {d:4s} {c:10s}: {_ramp_line(rows, d, c)}")
    return "\n".join(lines)
