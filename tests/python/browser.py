"""What the browser tests share: node and the pinned npm tools (tests/js, `npm ci`), Debian's Chromium, and a
PNG reader for the screenshots they take. The tests skip (with the reason) only when node or chromium is
absent, and fail when node is there but `npm ci` was not run in tests/js (scripts/test does both)."""
import os
import pathlib
import shutil
import struct
import zlib

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
JS = ROOT / "tests" / "js"
NODE = shutil.which("node")
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")


def node_installed():
    if NODE is None:
        pytest.skip("node is not installed: web-ifc and the browser tests run on node")
    for pkg in ["web-ifc", "three", "playwright-core"]:
        if not (JS / "node_modules" / pkg / "package.json").exists():
            pytest.fail(f"{pkg} is not installed: run `npm ci` in {JS} (scripts/test does)")


def chromium_installed():
    if not pathlib.Path(CHROMIUM).exists():
        pytest.skip(f"{CHROMIUM} not found: install Debian's chromium (scripts/test does)")


def read_png(path):
    """RGB pixels of an 8-bit, non-interlaced PNG (what Chromium writes)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack_from(">I4s", data, pos)
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    w, h, depth, colour, _, _, interlace = header
    assert depth == 8 and interlace == 0 and colour in (2, 6)
    n = 3 if colour == 2 else 4
    raw = zlib.decompress(idat)
    stride = w * n
    out = np.zeros((h, stride), dtype=np.int64)
    prev = np.zeros(stride, dtype=np.int64)
    for y in range(h):
        f, line = raw[y * (stride + 1)], np.frombuffer(raw, dtype=np.uint8, count=stride, offset=y * (stride + 1) + 1).astype(np.int64)
        cur = line.copy()
        if f == 1:
            for x in range(n, stride):
                cur[x] = (cur[x] + cur[x - n]) & 255
        elif f == 2:
            cur = (line + prev) & 255
        elif f == 3:
            for x in range(stride):
                cur[x] = (line[x] + ((cur[x - n] if x >= n else 0) + prev[x]) // 2) & 255
        elif f == 4:
            for x in range(stride):
                a, b, c = (cur[x - n] if x >= n else 0), prev[x], (prev[x - n] if x >= n else 0)
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                cur[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        out[y], prev = cur, cur
    return out.reshape(h, w, n)[:, :, :3]
