"""Writing a sweep's results: CSV, JSON and the polar plot, each written to a temporary
file and renamed into place, so that a crash never leaves a half-written result."""
from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from typing import Any, Sequence


def atomic_write(path: str, data: bytes) -> None:
    """Write `data` to `path` through a temporary file in the same folder + rename."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=os.path.basename(path))
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_csv(path: str, rows: Sequence[dict[str, Any]]) -> None:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    atomic_write(path, buf.getvalue().encode())


def write_json(path: str, payload: dict[str, Any]) -> None:
    atomic_write(path, (json.dumps(payload, indent=2) + "\n").encode())


def write_polar(path: str, robot: str, directions_deg: Sequence[float],
                curves: dict[str, Sequence[float]], labels: dict[str, str]) -> None:
    """One closed curve per controller: radius = largest impulse survived (N·s),
    angle = push direction."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    theta = np.deg2rad(np.append(directions_deg, directions_deg[0]))
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="polar")
    for name, values in curves.items():
        r = np.append(values, values[0])
        ax.plot(theta, r, marker="o", label=labels.get(name, name))
    ax.set_title(f"{robot}: largest impulse survived (N·s) by push direction", pad=20)
    ax.set_xticks(np.deg2rad(np.asarray(directions_deg)))
    ax.set_rlabel_position(112.5)
    ax.legend(loc="lower left", bbox_to_anchor=(-0.1, -0.12))
    fig.text(0.99, 0.01, "0° = push toward +x (forward), 90° = toward the left",
             ha="right", fontsize=8)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write(path, buf.getvalue())
