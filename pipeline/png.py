# SPDX-License-Identifier: GPL-3.0-or-later
"""An 8-bit RGB PNG writer with ``zlib`` and ``struct`` (no image library)."""

import struct
import zlib
from pathlib import Path

import numpy as np

__all__ = ["write_png"]


def write_png(path, picture):
    """Write an (h, w, 3) float 0..1 or uint8 array as an 8-bit RGB PNG."""
    data = np.asarray(picture)
    if data.dtype != np.uint8:
        data = (np.clip(data, 0.0, 1.0) * 255 + 0.5).astype(np.uint8)
    height, width = data.shape[:2]
    raw = np.concatenate([np.zeros((height, 1), np.uint8), data.reshape(height, -1)], 1)

    def chunk(kind, payload):
        return (struct.pack(">I", len(payload)) + kind + payload
                + struct.pack(">I", zlib.crc32(kind + payload) & 0xFFFFFFFF))

    Path(path).write_bytes(b"\x89PNG\r\n\x1a\n"
                           + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
                           + chunk(b"IDAT", zlib.compress(raw.tobytes(), 6))
                           + chunk(b"IEND", b""))
