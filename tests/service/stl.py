"""Small STL files for upload tests, written byte by byte (no mesh library involved)."""

from __future__ import annotations

import struct


def binary_stl(triangles: list[tuple[tuple[float, float, float], ...]]) -> bytes:
    out = bytearray(b"runup test terrain".ljust(80, b" "))
    out += struct.pack("<I", len(triangles))
    for tri in triangles:
        out += struct.pack("<3f", 0.0, 0.0, 1.0)
        for v in tri:
            out += struct.pack("<3f", *v)
        out += b"\0\0"
    return bytes(out)


def plane_stl(size: float = 1.0, z: float = 0.0) -> bytes:
    """A flat square [0, size]^2 at height z: two triangles."""
    a, b, c, d = (0, 0, z), (size, 0, z), (size, size, z), (0, size, z)
    return binary_stl([(a, b, c), (a, c, d)])


def nan_stl() -> bytes:
    nan = float("nan")
    return binary_stl([((0, 0, 0), (1, 0, 0), (nan, 1, 0))])
