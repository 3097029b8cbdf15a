"""Writing results: every file goes to a temporary name in its folder and is renamed
into place, so that a crash never leaves a half-written result. CSV, JSON and PNG
figures all go through `atomic_write`."""
from __future__ import annotations

import csv
import hashlib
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
        readable(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def readable(path: str) -> None:
    """Give `path` the mode a plain `open` would (mkstemp makes it owner-only)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, 0o666 & ~umask)


def write_csv(path: str, rows: Sequence[dict[str, Any]]) -> None:
    """Rows of one shape as CSV, the first row's keys as the header."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    atomic_write(path, buf.getvalue().encode())


def write_text(path: str, text: str) -> None:
    """`text` (UTF-8) to `path`, atomically."""
    atomic_write(path, text.encode())


def write_json(path: str, payload: dict[str, Any]) -> None:
    atomic_write(path, (json.dumps(payload, indent=2) + "\n").encode())


def write_npz(path: str, arrays: dict[str, Any]) -> None:
    """Named arrays as one compressed .npz."""
    import numpy as np

    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write(path, buf.getvalue())


def pyplot() -> Any:
    """matplotlib's pyplot on the Agg backend (no screen needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_figure(fig: Any, path: str, dpi: int = 110) -> None:
    """Write a matplotlib figure as PNG, atomically, and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    pyplot().close(fig)
    atomic_write(path, buf.getvalue())


def folder_digest(folder: str, suffixes: tuple[str, ...] | None = None) -> str:
    """A hash of the files under `folder` (their paths relative to it and their
    contents, in sorted order), of those whose names end in `suffixes` if given."""
    h = hashlib.sha256()
    for root, dirs, names in sorted(os.walk(folder)):
        dirs.sort()
        for name in sorted(names):
            if suffixes is None or name.endswith(suffixes):
                path = os.path.join(root, name)
                h.update(os.path.relpath(path, folder).encode())
                with open(path, "rb") as f:
                    h.update(hashlib.sha256(f.read()).digest())
    return h.hexdigest()
