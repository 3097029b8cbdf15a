"""Numbers and figures of the `hoap2` study, claim by claim against the paper: the
demonstrated against the learned and the reproduced trajectories (Fig. 4), the normal
force (Fig. 8) and the force estimated from the feet against the true one (Fig. 9), the
hand speed (Fig. 10), the ZMP path in the support polygon (Fig. 6b), and the largest
pull held by the ankle strategy alone and with the hip; and the readings x claims table
of the reproduction controller (`study.READINGS`) on the taught and the moved, turned
boards. Each file written atomically."""
from __future__ import annotations

import functools
import os
from typing import Any

import mujoco
import numpy as np

from mjxbal.envs.base import asset_path
from mjxbal.envs.hoap2.arm import board_frame
from mjxbal.envs.hoap2.env import OBS_NAMES
from mjxbal.envs.hoap2.model import FOOT_HALF, HIP_HALF_WIDTH, SOLE_AHEAD, support_hull
from mjxbal.files import pyplot, save_figure, write_csv, write_json
from mjxbal.robots.hoap2.demos import FADE_S, TITLES
from mjxbal.runner import readings
from mjxbal.runner.readings import Claim

COL = {n: i for i, n in enumerate(OBS_NAMES)}
CONTACT_S = 2.0   # the first contact (the reference's 1 s fade-in, the lean's 1.5 s ramp),
                  # left out of the force's steady figures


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
            "carried": obs[:, COL["force_carried"]], "held_s": held}


@functools.cache
def _hull() -> tuple[float, float, float]:
    return support_hull(mujoco.MjModel.from_xml_path(asset_path("hoap2.xml")))


def inside_support(zmp: np.ndarray) -> np.ndarray:
    """Whether each ZMP (relative to the ankles' midpoint) lies in the support polygon:
    the hull of the two soles' contact corners as they stood at the start."""
    heel, toe, side = _hull()
    return (zmp[:, 0] >= heel) & (zmp[:, 0] <= toe) & (np.abs(zmp[:, 1]) <= side)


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
        steady = rp["t"] > CONTACT_S
        ref = le["force"][i][:k]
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
            "steady_force_error_mean_n": _rounded(np.mean, rp["true"][steady] - ref[steady]),
            "steady_force_error_rms_n": _rounded(_rms, rp["true"][steady] - ref[steady]),
            "steady_feet_estimate_rms_n": _rounded(_rms, rp["feet"][steady]
                                                   - rp["true"][steady]),
            "reference_capped_share": _rounded(np.mean, rp["carried"][steady]
                                               < ref[steady] - 0.5, 3),
            # after the fade-in: the first second holds the snap from where the sponge
            # stood to the path's start
            "peak_speed_demo_mps": round(float(_speed(t, rec[:, :3])[moving].max()), 3),
            "peak_speed_model_mps": round(float(np.linalg.norm(le["velocity"][i],
                                                               axis=1)[moving].max()), 3),
            "mean_speed_demo_mps": round(float(_speed(t, rec[:, :3])[moving].mean()), 3),
            "zmp_inside_share": round(float(inside_support(rp["zmp"]).mean()), 3) if k else None,
            "teaching_fell": bool(te["failed"][i] > 0),
            "teaching_fell_at_s": (round(float(te["fell_at"][i]), 2)
                                   if te["failed"][i] > 0 else None),
            "teaching_peak_hip_weight": round(float(te["peak_hip_weight"][i]), 2),
            # the largest share of the weight off the feet while taught (a robot held up
            # by the teacher; a fall's last steps too)
            "teaching_peak_weight_off_feet": round(float(te["peak_weight_off_feet"][i]), 3)})
    return rows


def _rounded(f, x: np.ndarray, digits: int = 2) -> float | None:
    return round(float(f(x)), digits) if np.size(x) else None


def board_view(reading: dict[str, Any], board: str) -> dict[str, Any]:
    """One reading's phases with its reproduction on `board`, shaped as `demo_rows`
    reads them."""
    return {"teaching": reading["teaching"], "learning": reading["learning"],
            "reproduction": reading["boards"][board]}


def touch_rows(touched: dict[str, Any]) -> list[dict[str, Any]]:
    """Each board's pose estimated from the three touches against the true one: the turn
    (deg) and the face's offset along its normal and the origin's along it (mm)."""
    rows = []
    for name, true, est in zip(touched["names"], touched["true"], touched["estimate"],
                               strict=True):
        origin, axes = (np.asarray(a) for a in board_frame(true))
        off = axes.T @ (est[:3] - origin)
        rows.append({"board": name, "yaw_true_deg": round(float(np.degrees(true[3])), 2),
                     "yaw_error_deg": round(float(np.degrees(est[3] - true[3])), 2),
                     "origin_along_face_mm": round(float(np.hypot(off[0], off[1]) * 1000), 1),
                     "face_offset_mm": round(float(off[2] * 1000), 1)})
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


def trajectories_figure(views: dict[str, dict[str, Any]], out_dir: str) -> None:
    """Fig. 4: demonstrated, learned (retrieved from the model) and reproduced paths, a
    row per board."""
    names = next(iter(views.values()))["teaching"]["names"]
    fig, grid = pyplot().subplots(len(views), len(names), figsize=(4 * len(names),
                                                                   3.4 * len(views)),
                                  squeeze=False)
    for row, (board, r) in enumerate(views.items()):
        _trajectory_row(r, grid[row], board)
    grid[0, 0].legend(fontsize=7)
    save_figure(fig, os.path.join(out_dir, "trajectories.png"))


def _trajectory_row(r: dict[str, Any], axes: Any, board: str) -> None:
    te, le = r["teaching"], r["learning"]
    for i, (ax, name) in enumerate(zip(axes, te["names"], strict=True)):
        rec, rp = te["record"][i], reproduced(r, i)
        ax.plot(rec[:, 0], rec[:, 1], "k", lw=1.2, label="demonstrated")
        ax.plot(le["position"][i][:, 0], le["position"][i][:, 1], "r", lw=1, label="learned")
        ax.plot(rp["x"][:, 0], rp["x"][:, 1], "b", lw=0.8, alpha=0.8,
                label=f"reproduced ({rp['held_s']:.1f} s)")
        ax.set_title(f"{TITLES[name]}, {board} board", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("u along the board, m")
    axes[0].set_ylabel("v up the board, m")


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
    b.plot(rp["t"], rp["carried"], "r:", lw=0.8, label="carried by the lean (capped)")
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
    """Fig. 6b: the ZMP's path during each reproduction, in the two soles' outline and
    the support polygon (their contact corners' hull, dashed)."""
    fig, ax = pyplot().subplots(figsize=(4.5, 5))
    for side in (1, -1):
        y0 = side * HIP_HALF_WIDTH - FOOT_HALF[1]
        ax.add_patch(pyplot().Rectangle((y0, SOLE_AHEAD - FOOT_HALF[0]), 2 * FOOT_HALF[1],
                                        2 * FOOT_HALF[0], fill=False, color="k"))
    heel, toe, outer = _hull()
    ax.add_patch(pyplot().Rectangle((-outer, heel), 2 * outer, toe - heel, fill=False,
                                    color="k", ls="--", lw=0.8))
    for i, name in enumerate(r["teaching"]["names"]):
        z = reproduced(r, i)["zmp"]
        ax.plot(-z[:, 1], z[:, 0], ":", lw=1, label=TITLES[name])
    ax.set_aspect("equal")
    ax.set_xlabel("right <- y, m")
    ax.set_ylabel("x (forward), m")
    ax.set_title("ZMP during reproduction")
    ax.legend(fontsize=6)
    save_figure(fig, os.path.join(out_dir, "zmp.png"))


PULL_LABELS = {"ankle": "ankle strategy", "ankle_hip": "ankle + hip (joint-space rule)",
               "ankle_rns": "ankle + hip (Reaction Null Space)"}


def pulls_section(r: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """The largest steady pull on the hand held, per direction and strategy."""
    p = r["pulls"]
    names = p["strategies"]
    rows = [{"direction_deg": float(d),
             **{f"{n}_n": round(float(p[n][i]), 2) for n in names},
             **{f"{n}_fell": bool(p[f"{n}_fell"][i] > 0) for n in names},
             **{f"{n}_peak_hip_weight": round(float(p[f"{n}_peak_hip_weight"][i]), 2)
                for n in names[1:]}}
            for i, d in enumerate(p["direction_deg"])]
    write_csv(os.path.join(out_dir, "pulls.csv"), rows)
    fig = pyplot().figure(figsize=(5.5, 4.8))
    ax = fig.add_subplot(projection="polar")
    th = np.radians(np.append(p["direction_deg"], p["direction_deg"][0]))
    for n in names:
        ax.plot(th, np.append(p[n], p[n][0]), marker="o", label=PULL_LABELS[n])
    ax.set_title("largest steady pull on the hand held, N", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    save_figure(fig, os.path.join(out_dir, "pulls.png"))
    out = {"rows": rows, "limit_n": p["limit"]}
    for n in names:
        out[f"{n}_mean_n"] = round(float(np.mean(p[n])), 2)
    for n in names[1:]:
        out[f"directions_{n}_better"] = int(np.sum(p[n] > p["ankle"]))
        out[f"directions_{n}_worse"] = int(np.sum(p[n] < p["ankle"]))
    return out


def _standing_rows(result: dict[str, Any], taught: bool) -> list[dict[str, Any]]:
    return [d for b, rows in result.items() if (b == "taught") == taught for d in rows]


def _standing(taught: bool):
    def measure(result: dict[str, Any]) -> str:
        rows = _standing_rows(result, taught)
        return f"{sum(not d['reproduction_fell'] for d in rows)}/{len(rows)}"
    return measure


def _all(figure: str) -> bool:
    done, total = figure.split("/")
    return done == total


def _stood(key: str, f, taught: bool = True):
    """`f` over `key` of the reproductions that stood, on the taught board (or the
    moved ones); None where none stood."""
    def measure(result: dict[str, Any]) -> Any:
        values = [d[key] for d in _standing_rows(result, taught)
                  if not d["reproduction_fell"] and d[key] is not None]
        return round(float(f(values)), 2) if values else None
    return measure


def _at_most(limit: float):
    return lambda x: None if x is None else x <= limit


REPRODUCTION_CLAIMS = (
    Claim("reproduced standing, taught board", "all four (Fig. 4)", _standing(True), _all),
    Claim("reproduced standing, boards moved 5 cm and turned 15 deg", "a new board's pose "
          "(the surface's frame, three touches)", _standing(False), _all),
    Claim("taught board: worst mean force error of those standing, N", "10-20 N, no "
          "rescaling (Fig. 9)", _stood("steady_force_error_mean_n", lambda v: max(map(abs, v))),
          _at_most(2.0)),
    Claim("taught board: worst force rms of those standing, N", "the reference tracked",
          _stood("steady_force_error_rms_n", max), _at_most(3.0)),
    Claim("taught board: worst feet-estimate rms of those standing, N", "the force "
          "estimated from the feet (Fig. 9)", _stood("steady_feet_estimate_rms_n", max),
          _at_most(2.0)),
    Claim("least share of time with the ZMP in the soles, any board", "inside the support "
          "polygon (Fig. 6b)",
          lambda r: min(d["zmp_inside_share"] for rows in r.values() for d in rows),
          lambda x: x >= 1.0),
)


def readings_section(result: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """demonstrations.csv (every reading x board x demonstration), the readings x claims
    table, touches.csv, and the faithful reading's figures."""
    rd = result["teaching_readings"]
    per: dict[str, dict[str, list]] = {}
    rows = []
    for name, reading in rd.items():
        per[name] = {b: demo_rows(board_view(reading, b)) for b in reading["boards"]}
        rows += [{"reading": name, "board": b, **d} for b, ds in per[name].items() for d in ds]
    write_csv(os.path.join(out_dir, "demonstrations.csv"), rows)
    table = readings.write(out_dir, result["readings"], REPRODUCTION_CLAIMS, per,
                           stem="hoap2_readings")
    first = next(iter(rd.values()))
    touches = touch_rows(first["touch"])
    write_csv(os.path.join(out_dir, "touches.csv"), touches)
    views = {b: board_view(first, b) for b in first["boards"]}
    write_records(views["taught"], out_dir)
    trajectories_figure(views, out_dir)
    force_figure(views["taught"], out_dir)
    zmp_figure(views["taught"], out_dir)
    return {"demonstrations": rows, "readings_table": table, "touches": touches}


def write(result: dict[str, Any], out_dir: str, timings: dict[str, float]) -> dict[str, Any]:
    """demonstrations.csv, hoap2_readings.{md,csv,json}, touches.csv, record_<name>.csv,
    trajectories/force_speed/zmp/pulls.png, pulls.csv, hoap2.json."""
    payload: dict[str, Any] = {"robot": "hoap2", "board": result["board"],
                               "settings": result["settings"]}
    if "teaching_readings" in result:
        payload.update(readings_section(result, out_dir))
    if "pulls" in result:
        payload["pulls"] = pulls_section(result, out_dir)
    payload["timings"] = timings
    write_json(os.path.join(out_dir, "hoap2.json"), payload)
    return payload


def summary(payload: dict[str, Any]) -> str:
    """The printed digest: one line per reading x board x demonstration, one for the
    pulls."""
    lines = []
    for d in payload.get("demonstrations", []):
        lines.append(
            f"{d['reading'][:22]:22s} {d['board'][:20]:20s} {d['demonstration']:12s} held "
            f"{d['reproduction_held_s']:5.1f}/{d['duration_s']:.0f} s, force error mean "
            f"{d['steady_force_error_mean_n']} rms {d['steady_force_error_rms_n']} N, feet "
            f"{d['steady_feet_estimate_rms_n']} N, ZMP in {d['zmp_inside_share']}")
    if "pulls" in payload:
        p = payload["pulls"]
        lines.append(f"pulls: ankle alone {p['ankle_mean_n']} N mean; joint-space hip rule "
                     f"{p['ankle_hip_mean_n']} N (better in {p['directions_ankle_hip_better']}, "
                     f"worse in {p['directions_ankle_hip_worse']} directions); RNS "
                     f"{p['ankle_rns_mean_n']} N (better in {p['directions_ankle_rns_better']}, "
                     f"worse in {p['directions_ankle_rns_worse']})")
    return "\n".join(lines)
