"""A sweep's figures beyond the table: the polar plot (each drawn column, bounds dashed,
the legend under the plot), the survival map of every controller (direction × impulse),
and the training's learning curve where the robot's training reports one."""
from __future__ import annotations

import os
import textwrap
from typing import Any

import numpy as np

from mjxbal.files import pyplot, save_figure, write_csv
from mjxbal.runner.sweep import Column, LearningCurve, SweepResult


def polar(path: str, robot: str, result: SweepResult, columns: list[Column]) -> None:
    """One closed curve per drawn column: radius = largest impulse survived (N·s),
    angle = push direction; a bound dashed, a column's band shaded."""
    plt = pyplot()
    dirs = np.asarray(result.directions_deg)
    theta = np.deg2rad(np.append(dirs, dirs[0]))
    drawn = sum(bool(c.polar_label) for c in columns)
    fig = plt.figure(figsize=(6, 6.2 + 0.22 * drawn))   # the legend's rows below the plot
    ax = fig.add_subplot(projection="polar")
    for c in columns:
        if c.polar_label:
            r = np.asarray(c.values, float)
            style = dict(ls="--", color="0.45", lw=1.2) if c.dashed else dict(marker="o")
            line, = ax.plot(theta, np.append(r, r[0]), label=c.polar_label, **style)
            if c.band is not None:
                lo, hi = (np.append(np.asarray(b, float), b[0]) for b in c.band)
                ax.fill_between(theta, lo, hi, color=line.get_color(), alpha=0.2)
    ax.set_title(f"{robot}: largest impulse survived (N·s) by push direction\n"
                 "0° = push toward +x (forward), 90° = toward the left", pad=20, fontsize=11)
    ax.set_xticks(np.deg2rad(dirs))
    ax.set_rlabel_position(112.5)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), frameon=False, fontsize=9)
    save_figure(fig, path)


def survival_fraction(result: SweepResult, controller: str) -> np.ndarray:
    """(directions, impulses): 1/0 for one controller, the fraction of its learners
    that survived where it stacks several."""
    found = np.asarray(result.survived(controller), float)
    return found.mean(axis=tuple(range(2, found.ndim))) if found.ndim > 2 else found


def survival_maps(path: str, robot: str, result: SweepResult, labels: dict[str, str]) -> None:
    """One panel per controller: which pushes (direction × impulse) it survived."""
    plt = pyplot()
    controllers = result.controllers()
    names = [n for n in labels if n in controllers]
    names += [n for n in controllers if n not in names]
    dirs, imps = np.asarray(result.directions_deg), np.asarray(result.impulses)
    fig, axes = plt.subplots(1, len(names), figsize=(3.6 * len(names) + 1.0, 3.6),
                             sharey=True, squeeze=False)
    step = imps[1] - imps[0] if imps.size > 1 else 1.0
    extent = (imps[0] - step / 2, imps[-1] + step / 2, -0.5, dirs.size - 0.5)
    for ax, name in zip(axes[0], names, strict=True):
        image = ax.imshow(survival_fraction(result, name), origin="lower", aspect="auto",
                          extent=extent, cmap="viridis", vmin=0.0, vmax=1.0,
                          interpolation="nearest")
        ax.set_title(textwrap.fill(labels.get(name, name), 34), fontsize=8.5)
        ax.set_xlabel("impulse (N·s)")
    axes[0][0].set_yticks(range(dirs.size), [f"{d:g}°" for d in dirs])
    axes[0][0].set_ylabel("push direction")
    fig.colorbar(image, ax=list(axes[0]), label="survived (fraction of learners)", shrink=0.9)
    fig.suptitle(f"{robot}: the pushes each controller survived", fontsize=11, y=1.08)
    save_figure(fig, path)


def learning_curve(png: str, csv: str, robot: str, curve: LearningCurve) -> None:
    """The training's curve as a plot and as a table (one row per x)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for i, (label, values) in enumerate(curve.series.items()):
        ax.plot(curve.x, values, label=label, lw=1.6 if i == 0 else 1.0,
                ls="-" if i == 0 else "--")
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.set_xlabel(curve.x_label)
    ax.set_ylabel(curve.y_label)
    ax.set_title(f"{robot}: the sweep's training", fontsize=11)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, frameon=False)
    save_figure(fig, png)
    write_csv(csv, [{curve.x_label: x} | {k: v[i] for k, v in curve.series.items()}
                    for i, x in enumerate(curve.x)])


def write_all(out_dir: str, robot: str, result: SweepResult, columns: list[Column],
              labels: dict[str, str]) -> list[str]:
    """polar.png, survival.png and (where the training reports one) learning.png and
    learning.csv under `out_dir`; returns the names written."""
    polar(os.path.join(out_dir, "polar.png"), robot, result, columns)
    survival_maps(os.path.join(out_dir, "survival.png"), robot, result, labels)
    written = ["polar.png", "survival.png"]
    curve: Any = result.trained.get("learning_curve") if isinstance(result.trained, dict) else None
    if isinstance(curve, LearningCurve):
        learning_curve(os.path.join(out_dir, "learning.png"),
                       os.path.join(out_dir, "learning.csv"), robot, curve)
        written += ["learning.png", "learning.csv"]
    return written
