"""Numbers and figures of the `hoap2` study, claim by claim against the paper: the
demonstrated against the learned and the reproduced trajectories (Fig. 4), the normal
force (Fig. 8) and the force estimated from the feet against the true one (Fig. 9), the
hand speed (Fig. 10), the ZMP path in the support polygon (Fig. 6b), and the largest
pull held by the ankle strategy alone and with the hip; each file written atomically."""
from __future__ import annotations

import os
from typing import Any

import numpy as np

from mjxbal.envs.hoap2.env import OBS_NAMES
from mjxbal.envs.hoap2.model import FOOT_HALF, HIP_HALF_WIDTH, SOLE_AHEAD
from mjxbal.files import pyplot, save_figure, write_csv, write_json
from mjxbal.robots.hoap2.demos import FADE_S, TITLES

COL = {n: i for i, n in enumerate(OBS_NAMES)}


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else float("nan")


def _speed(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.linalg.norm(np.gradient(x, t, axis=0), axis=1)


def reproduced(r: dict[str, Any], i: int) -> dict[str, np.ndarray]:
    """Demonstration i's reproduction on the robot, resampled at the record's times and
    cut where the robot fell: time, position (u, v, n), true and estimated force, ZMP."""
    rep, t = r["reproduction"], r["teaching"]["t"][i]
    dt = rep["control_dt"]
    held = min(float(rep["end_step"][i]) * dt, float(t[-1]))
    keep = t <= held
    steps = np.arange(rep["obs"].shape[1]) * dt
    obs = np.stack([np.interp(t[keep], steps, rep["obs"][i, :, j])
                    for j in range(rep["obs"].shape[2])], 1)
    return {"t": t[keep], "x": obs[:, :3], "true": obs[:, COL["force_true"]],
            "feet": obs[:, COL["force_feet"]], "zmp": obs[:, [COL["zmp_x"], COL["zmp_y"]]],
            "held_s": held}


def inside_support(zmp: np.ndarray) -> np.ndarray:
    """Whether each ZMP (relative to the ankles' midpoint) lies in the two soles' hull."""
    x_ok = (zmp[:, 0] >= SOLE_AHEAD - FOOT_HALF[0]) & (zmp[:, 0] <= SOLE_AHEAD + FOOT_HALF[0])
    return x_ok & (np.abs(zmp[:, 1]) <= HIP_HALF_WIDTH + FOOT_HALF[1])


def demo_rows(r: dict[str, Any]) -> list[dict[str, Any]]:
    """One row of numbers per demonstration (model fit, reproduction, force, speed)."""
    te, le = r["teaching"], r["learning"]
    rows = []
    for i, name in enumerate(te["names"]):
        t, rec = te["t"][i], te["record"][i]
        rp = reproduced(r, i)
        k = rp["t"].size
        moving = t > FADE_S
        extent = float(np.ptp(rec[:, :2], axis=0).max())
        model_err = np.linalg.norm(le["position"][i][:, :2] - rec[:, :2], axis=1)
        rep_err = np.linalg.norm(rp["x"][:, :2] - le["position"][i][:k, :2], axis=1)
        rows.append({
            "demonstration": name, "duration_s": float(te["durations"][i]),
            "extent_m": round(extent, 4),
            "model_rms_m": round(_rms(model_err), 4),
            "model_force_rms_n": round(_rms(le["force"][i] - rec[:, 3]), 2),
            "demo_force_min_n": round(float(rec[:, 3].min()), 1),
            "demo_force_mean_n": round(float(rec[:, 3].mean()), 1),
            "demo_force_max_n": round(float(rec[:, 3].max()), 1),
            "reproduction_held_s": round(rp["held_s"], 2),
            "reproduction_fell": bool(r["reproduction"]["failed"][i] > 0),
            "reproduction_rms_m": round(_rms(rep_err), 4),
            "reproduced_force_rms_n": round(_rms(rp["true"] - le["force"][i][:k]), 2),
            "feet_estimate_rms_n": round(_rms(rp["feet"] - rp["true"]), 2),
            "reproduced_force_mean_n": round(float(rp["true"].mean()), 2) if k else None,
            # after the fade-in: the first second holds the snap from where the sponge
            # stood to the path's start
            "peak_speed_demo_mps": round(float(_speed(t, rec[:, :3])[moving].max()), 3),
            "peak_speed_model_mps": round(float(np.linalg.norm(le["velocity"][i],
                                                               axis=1)[moving].max()), 3),
            "mean_speed_demo_mps": round(float(_speed(t, rec[:, :3])[moving].mean()), 3),
            "zmp_inside_share": round(float(inside_support(rp["zmp"]).mean()), 3) if k else None,
            "teaching_fell": bool(te["failed"][i] > 0),
            "teaching_peak_hip_weight": round(float(te["peak_hip_weight"][i]), 2)})
    return rows


def write_records(r: dict[str, Any], out_dir: str) -> None:
    """record_<name>.csv: each demonstration as recorded, in the board's frame: time,
    position, velocity, acceleration (finite differences) and normal force."""
    te, le = r["teaching"], r["learning"]
    for i, name in enumerate(te["names"]):
        x, f = te["record"][i][:, :3], te["record"][i][:, 3]
        v, a = le["record_velocity"][i], le["record_acceleration"][i]
        rows = [{"t": round(float(te["t"][i][k]), 4),
                 **{f"{q}_{ax}": round(float(arr[k, j]), 5)
                    for q, arr in (("x", x), ("v", v), ("a", a))
                    for j, ax in enumerate("uvn")},
                 "force_n": round(float(f[k]), 3)} for k in range(x.shape[0])]
        write_csv(os.path.join(out_dir, f"record_{name}.csv"), rows)


def trajectories_figure(r: dict[str, Any], out_dir: str) -> None:
    """Fig. 4: demonstrated, learned (retrieved from the model) and reproduced paths."""
    te, le = r["teaching"], r["learning"]
    fig, axes = pyplot().subplots(1, len(te["names"]), figsize=(4 * len(te["names"]), 3.6))
    for i, (ax, name) in enumerate(zip(np.atleast_1d(axes), te["names"], strict=True)):
        rec, rp = te["record"][i], reproduced(r, i)
        ax.plot(rec[:, 0], rec[:, 1], "k", lw=1.2, label="demonstrated")
        ax.plot(le["position"][i][:, 0], le["position"][i][:, 1], "r", lw=1, label="learned")
        ax.plot(rp["x"][:, 0], rp["x"][:, 1], "b", lw=0.8, alpha=0.8,
                label=f"reproduced ({rp['held_s']:.1f} s)")
        ax.set_title(TITLES[name], fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("u along the board, m")
    np.atleast_1d(axes)[0].set_ylabel("v up the board, m")
    np.atleast_1d(axes)[0].legend(fontsize=7)
    save_figure(fig, os.path.join(out_dir, "trajectories.png"))


def force_figure(r: dict[str, Any], out_dir: str, i: int = 0) -> None:
    """Figs. 8, 9 and 10 for demonstration i: the normal force demonstrated, learned and
    reproduced, the feet's estimate against the true force, and the hand's speed."""
    te, le = r["teaching"], r["learning"]
    t, rec, rp = te["t"][i], te["record"][i], reproduced(r, i)
    fig, (a, b, c) = pyplot().subplots(3, 1, figsize=(8, 8), sharex=True)
    a.plot(t, rec[:, 3], "k", lw=0.8, label="demonstrated (board contact)")
    a.plot(t, le["force"][i], "r", label="learned")
    a.axhspan(10, 20, color="0.9", label="paper's 10-20 N")
    a.set_ylabel("normal force, N")
    a.legend(fontsize=7)
    b.plot(rp["t"], rp["true"], "k", lw=0.8, label="reproduced: true contact force")
    b.plot(rp["t"], rp["feet"], "b", lw=0.8, label="estimated from the feet")
    b.plot(t, le["force"][i], "r", lw=0.8, label="reference (learned)")
    b.set_ylabel("normal force, N")
    b.legend(fontsize=7)
    c.plot(t, _speed(t, rec[:, :3]), "k", lw=0.8, label="demonstrated")
    c.plot(t, np.linalg.norm(le["velocity"][i], axis=1), "r", label="learned")
    c.set_ylabel("hand speed, m/s")
    c.set_xlabel("time, s")
    c.legend(fontsize=7)
    a.set_title(f"hoap2 {TITLES[te['names'][i]]}: force and speed")
    save_figure(fig, os.path.join(out_dir, "force_speed.png"))


def zmp_figure(r: dict[str, Any], out_dir: str) -> None:
    """Fig. 6b: the ZMP's path during each reproduction, in the two soles' outline."""
    fig, ax = pyplot().subplots(figsize=(4.5, 5))
    for side in (1, -1):
        y0 = side * HIP_HALF_WIDTH - FOOT_HALF[1]
        ax.add_patch(pyplot().Rectangle((y0, SOLE_AHEAD - FOOT_HALF[0]), 2 * FOOT_HALF[1],
                                        2 * FOOT_HALF[0], fill=False, color="k"))
    for i, name in enumerate(r["teaching"]["names"]):
        z = reproduced(r, i)["zmp"]
        ax.plot(-z[:, 1], z[:, 0], ":", lw=1, label=TITLES[name])
    ax.set_aspect("equal")
    ax.set_xlabel("right <- y, m")
    ax.set_ylabel("x (forward), m")
    ax.set_title("ZMP during reproduction")
    ax.legend(fontsize=6)
    save_figure(fig, os.path.join(out_dir, "zmp.png"))


def pulls_section(r: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """The largest steady pull on the hand held, per direction and strategy."""
    p = r["pulls"]
    rows = [{"direction_deg": float(d), "ankle_n": round(float(a), 2),
             "ankle_hip_n": round(float(h), 2), "ankle_fell": bool(fa > 0),
             "ankle_hip_fell": bool(fh > 0), "peak_hip_weight": round(float(w), 2)}
            for d, a, h, fa, fh, w in zip(p["direction_deg"], p["ankle"], p["ankle_hip"],
                                          p["ankle_fell"], p["ankle_hip_fell"],
                                          p["peak_hip_weight"], strict=True)]
    write_csv(os.path.join(out_dir, "pulls.csv"), rows)
    fig = pyplot().figure(figsize=(4.5, 4.5))
    ax = fig.add_subplot(projection="polar")
    th = np.radians(np.append(p["direction_deg"], p["direction_deg"][0]))
    for key, label in (("ankle", "ankle strategy"), ("ankle_hip", "ankle + hip")):
        ax.plot(th, np.append(p[key], p[key][0]), marker="o", label=label)
    ax.set_title("largest steady pull on the hand held, N", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    save_figure(fig, os.path.join(out_dir, "pulls.png"))
    return {"rows": rows, "limit_n": p["limit"],
            "ankle_mean_n": round(float(np.mean(p["ankle"])), 2),
            "ankle_hip_mean_n": round(float(np.mean(p["ankle_hip"])), 2),
            "directions_hip_better": int(np.sum(p["ankle_hip"] > p["ankle"])),
            "directions_hip_worse": int(np.sum(p["ankle_hip"] < p["ankle"]))}


def write(result: dict[str, Any], out_dir: str, timings: dict[str, float]) -> dict[str, Any]:
    """demonstrations.csv, record_<name>.csv, trajectories/force_speed/zmp/pulls.png,
    pulls.csv, hoap2.json."""
    payload: dict[str, Any] = {"robot": "hoap2", "board": result["board"],
                               "settings": result["settings"]}
    if "teaching" in result:
        rows = demo_rows(result)
        write_csv(os.path.join(out_dir, "demonstrations.csv"), rows)
        write_records(result, out_dir)
        trajectories_figure(result, out_dir)
        force_figure(result, out_dir)
        zmp_figure(result, out_dir)
        payload["demonstrations"] = rows
    if "pulls" in result:
        payload["pulls"] = pulls_section(result, out_dir)
    payload["timings"] = timings
    write_json(os.path.join(out_dir, "hoap2.json"), payload)
    return payload


def summary(payload: dict[str, Any]) -> str:
    """The printed digest: one line per demonstration and one for the pulls."""
    lines = []
    for d in payload.get("demonstrations", []):
        lines.append(
            f"{d['demonstration']:12s} model rms {d['model_rms_m'] * 1000:.1f} mm of "
            f"{d['extent_m'] * 1000:.0f} mm, force {d['model_force_rms_n']} N; reproduction "
            f"held {d['reproduction_held_s']} of {d['duration_s']:.0f} s, rms "
            f"{d['reproduction_rms_m'] * 1000:.1f} mm, force rms {d['reproduced_force_rms_n']} N, "
            f"feet estimate rms {d['feet_estimate_rms_n']} N; peak speed "
            f"{d['peak_speed_demo_mps']} m/s")
    if "pulls" in payload:
        p = payload["pulls"]
        lines.append(f"pulls: ankle alone {p['ankle_mean_n']} N mean, ankle + hip "
                     f"{p['ankle_hip_mean_n']} N; hip better in {p['directions_hip_better']} "
                     f"directions, worse in {p['directions_hip_worse']}")
    return "\n".join(lines)
