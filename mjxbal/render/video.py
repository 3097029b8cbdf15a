"""Writing a clip: MP4 (H.264) through imageio's ffmpeg plugin, GIF through Pillow; each
to a temporary file in the target's folder, renamed into place when complete."""
from __future__ import annotations

import os
import tempfile
import warnings
from typing import Sequence

import numpy as np

from mjxbal.files import readable

FORMATS = (".mp4", ".gif")


def write(path: str, frames: Sequence[np.ndarray], fps: float) -> None:
    """`frames` (height, width, 3 uint8, all one size) as a clip at `fps` to `path`,
    whose extension (.mp4 or .gif) picks the format."""
    ext = os.path.splitext(path)[1].lower()
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=ext)
    os.close(fd)
    try:
        if ext == ".gif":
            from PIL import Image

            images = [Image.fromarray(f) for f in frames]
            images[0].save(tmp, save_all=True, append_images=images[1:],
                           duration=round(1000 / fps), loop=0)
        else:
            import imageio.v2 as imageio

            with warnings.catch_warnings():   # JAX warns on any fork; ffmpeg is exec'd at once
                warnings.filterwarnings("ignore", "os.fork", RuntimeWarning)
                imageio.mimwrite(tmp, list(frames), fps=fps, codec="libx264", quality=7,
                                 macro_block_size=8)
        readable(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def read(path: str) -> list[np.ndarray]:
    """A written clip's frames, for checks."""
    import imageio.v3 as iio

    return list(iio.imiter(path))
