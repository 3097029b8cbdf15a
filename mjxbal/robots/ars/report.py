"""Numbers and figures of the `ars` study: the readings x claims table of the shared
learner, the criterion's choice, and the per-push protocol's ratios and learning
curves; each file written atomically."""
from __future__ import annotations

import os
from typing import Any

import numpy as np

from mjxbal.files import pyplot, save_figure, write_csv, write_json
from mjxbal.robots.ars.study import READINGS, ArsStudy
from mjxbal.runner import readings
from mjxbal.runner.readings import Claim

CLAIMS = (
    Claim("every direction", "1.01-1.14 x the arms held in every direction",
          lambda r: r["min_median_ratio"], lambda x: x >= 1.01),
    Claim("mean ratio", "1.01-1.14 (issue's goal: mean >= 1.05)",
          lambda r: r["mean_ratio"], lambda x: x >= 1.05),
    Claim("below the arms held", "never (learner x direction cells below)",
          lambda r: r["cells_below"], lambda x: x == 0),
    Claim("most gain at 0/90/180/270", "the cardinal directions' ratio above the others'",
          lambda r: r["cardinal_gain"], lambda x: x > 0),
    Claim("mirror symmetry", "ARS(theta) = ARS(360 - theta) (mismatched cells)",
          lambda r: r["mirror_mismatches"], lambda x: x == 0),
)


def circle_mean(folded_deg: Any, values: Any) -> float:
    """The mean over the whole circle of figures given on directions folded onto
    0-180 deg: every direction but 0 and 180 deg stands for itself and its mirror."""
    d, v = np.asarray(folded_deg, float), np.asarray(values, float)
    weight = np.where(np.isclose(d, 0.0) | np.isclose(d, 180.0), 1.0, 2.0)
    return round(float((weight * v).sum() / weight.sum()), 4)


def per_push_figures(pp: dict[str, Any]) -> dict[str, Any]:
    """Per folded direction and seed, the per-push threshold after the last episode:
    the baseline's plus the impulses above it survived before the first that was not
    (a lost baseline cell counts one below it; all survived: censored at the top)."""
    ok = np.asarray(pp["survived"])[..., -1]          # (dirs, offsets, seeds)
    base = np.asarray(pp["baseline"], float)
    first_fail = np.where(ok.all(1), ok.shape[1], np.argmin(ok, axis=1))   # (dirs, seeds)
    step = pp["offsets"][1] - pp["offsets"][0] if len(pp["offsets"]) > 1 else 1.0
    thr = base[:, None] + (first_fail - 1) * step
    median = np.median(thr, axis=1)
    return {"directions_deg": pp["directions_deg"], "baseline": base.tolist(),
            "per_seed": thr.tolist(), "median": median.tolist(),
            "ratio": (median / base).round(4).tolist(),
            "mean_ratio_circle": circle_mean(pp["directions_deg"], median / base),
            "censored": int((first_fail == ok.shape[1]).sum()),
            "baseline_cell_lost": int((~ok[:, 0]).sum()),
            "episodes_mean": float(np.asarray(pp["episodes"])[..., -1].mean()),
            "seeds": pp["seeds"]}


def learning_curves(pp: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """Fraction of tables whose greedy policy survives its push, per impulse above the
    threshold, against training episodes (PNG and JSON)."""
    ok = np.asarray(pp["survived"], float)             # (dirs, offsets, seeds, points)
    x = (np.arange(ok.shape[-1]) + 1) * pp["every"]
    frac = ok.mean(axis=(0, 2))                        # (offsets, points)
    fig, ax = pyplot().subplots(figsize=(7, 4))
    for o, row in zip(pp["offsets"], frac, strict=True):
        ax.plot(x, row, marker="o", ms=3, label=f"threshold + {o:g} N·s")
    ax.set_xlabel("training episodes (episode lengths of env steps) per table")
    ax.set_ylabel("greedy policy survives its push")
    ax.set_ylim(-0.02, 1.02)
    ax.legend()
    ax.set_title(f"per-push Q-learning, {ok.shape[0]} directions x {pp['seeds']} seeds")
    save_figure(fig, os.path.join(out_dir, "per_push_curves.png"))
    return {"episodes": x.tolist(), "survived_fraction": frac.round(4).tolist()}


def write(result: ArsStudy, out_dir: str, timings: dict[str, Any]) -> dict[str, Any]:
    os.makedirs(out_dir, exist_ok=True)
    payload: dict[str, Any] = {"settings": vars(result.settings) | {"parts": list(
        result.settings.parts)}, "timings": timings, "chosen": result.chosen}
    if result.shared:
        rows = readings.write(out_dir, READINGS, CLAIMS, result.shared)
        payload["shared"] = result.shared
        payload["readings_rows"] = rows
        write_csv(os.path.join(out_dir, "ratios.csv"), [
            {"reading": n, "direction_deg": d, "baseline": b, "median_ratio": m}
            for n, r in result.shared.items()
            for d, b, m in zip(r["directions_deg"], r["baseline"], r["median_ratio"],
                               strict=True)])
    if result.per_push is not None:
        payload["per_push"] = per_push_figures(result.per_push)
        payload["per_push_curves"] = learning_curves(result.per_push, out_dir)
    if result.authority is not None:
        au = result.authority
        payload["authority"] = au | {"mean_ratio_circle": [
            circle_mean(au["directions_deg"], r) for r in au["ratio"]]}
    write_json(os.path.join(out_dir, "study.json"), payload)
    return payload


def summary(payload: dict[str, Any]) -> str:
    lines = []
    for name, r in payload.get("shared", {}).items():
        lines.append(f"{name:>26}: min median ratio {r['min_median_ratio']:.3f}, mean "
                     f"{r['mean_ratio']:.3f}, cells below {r['cells_below']}")
    if payload.get("chosen"):
        lines.append(f"chosen: {payload['chosen']}")
    pp = payload.get("per_push")
    if pp:
        lines.append("per-push ratio by direction: " + " ".join(
            f"{d:g}:{r:.3f}" for d, r in zip(pp["directions_deg"], pp["ratio"], strict=True)))
    au = payload.get("authority")
    if au:
        for step, extra in zip(au["start_steps"], au["extra"], strict=True):
            lines.append(f"best single swing from control step {step}: +N·s by direction "
                         + " ".join(f"{d:g}:{e}" for d, e in zip(au["directions_deg"], extra,
                                                                  strict=True)))
    return "\n".join(lines)
