"""`python -m mjxbal.sweep --robot nao`: run the `nao` sweep and write sweep.csv,
sweep.json and polar.png (arms still, ad-hoc and DQN on one plot)."""
from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable

from mjxbal.sweep import nao as nao_sweep
from mjxbal.sweep import output


def main(args: argparse.Namespace, log: Callable[[str], None], t0: float,
         versions: dict[str, str]) -> int:
    from mjxbal.sweep.checkpoint import SettingsMismatch

    settings = nao_sweep.NaoSweepSettings(
        directions=args.directions, resolution=args.resolution, max_impulse=args.max_impulse,
        seeds=args.seeds, episodes=args.episodes, seed=args.seed, chunk=args.chunk,
        devices=args.devices)
    try:
        result = nao_sweep.run(settings, args.out, args.resume, log)
    except SettingsMismatch as e:
        print(f"python -m mjxbal.sweep: error: {e}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - t0
    r = nao_sweep.ranges(result)
    top = float(result.impulses[-1])
    rows = []
    for i, deg in enumerate(result.directions_deg):
        rows.append({"direction_deg": float(deg),
                     "arms_still_impulse": float(r["arms_still"][i]),
                     "adhoc_impulse": float(r["adhoc"][i]),
                     "dqn_impulse": float(r["dqn"][i]),
                     "dqn_best_seed_impulse": float(r["dqn_best"][i]),
                     "any_at_max": bool(max(r["arms_still"][i], r["adhoc"][i],
                                            r["dqn_best"][i]) >= top)})
    meta = {
        "seed": args.seed, "seeds": args.seeds, "episodes": args.episodes,
        "directions": args.directions, "resolution": args.resolution,
        "max_impulse": args.max_impulse, "horizon_s": settings.horizon,
        "wall_time_s": round(wall, 2), "compile_s": round(result.compile_s, 2),
        "run_s": round(result.run_s, 2), "env_steps": result.env_steps,
        "physics_steps": result.physics_steps,
        "physics_steps_per_s": round(result.physics_steps / max(result.run_s, 1e-9), 1),
        "dqn_train_episodes_per_seed": result.train_episodes.tolist(),
        "dqn_train_mean_time_balanced_s": [round(float(x), 3) for x in result.train_time_balanced],
        "dqn_impulse_per_seed": r["dqn_per_seed"].tolist(),
        "nonfinite_episodes": result.nonfinite,
        "versions": versions,
    }
    output.write_csv(os.path.join(args.out, "sweep.csv"), rows)
    output.write_json(os.path.join(args.out, "sweep.json"),
                      {"robot": "nao", "rows": rows, "meta": meta})
    output.write_polar(os.path.join(args.out, "polar.png"), "nao", result.directions_deg,
                       {c: r[c] for c in nao_sweep.CONTROLLERS}, nao_sweep.LABELS)
    print(f"{'direction':>9}  {'arms still':>10}  {'ad-hoc':>7}  {'DQN med':>7}  {'DQN best':>8}   (N·s)")
    for row in rows:
        print(f"{row['direction_deg']:>8.0f}°  {row['arms_still_impulse']:>10.2f}  "
              f"{row['adhoc_impulse']:>7.2f}  {row['dqn_impulse']:>7.2f}  "
              f"{row['dqn_best_seed_impulse']:>8.2f}")
    print(f"wall {wall:.1f} s (compile {result.compile_s:.1f} s), {result.env_steps} env steps "
          f"({result.physics_steps} physics steps), {meta['physics_steps_per_s']:.0f} physics "
          f"steps/s; non-finite episodes {result.nonfinite}; wrote {args.out}/sweep.csv, "
          "sweep.json, polar.png")
    return 0
