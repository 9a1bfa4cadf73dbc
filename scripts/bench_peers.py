"""Times the established readers on the files `asbuilt bench io` wrote, for a side-by-side comparison.

Usage: python bench_peers.py REPEAT XYZ PLY LAS  → one JSON object on stdout: {"peer/format": best seconds}.
A peer that is not installed is left out (reported as missing), never faked.
"""
import json
import sys
import time


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        n = fn()
        times.append(time.perf_counter() - t)
    return min(times), n


def main():
    repeat, xyz, ply, las = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
    out, missing = {}, []
    try:
        import pandas as pd

        def pandas_xyz():
            return len(pd.read_csv(xyz, sep=" ", header=None, engine="c", dtype="float64"))

        out["pandas/xyz"] = best(pandas_xyz, repeat)
    except ImportError:
        missing.append("pandas")
    try:
        import open3d as o3d

        for name, path in (("xyz", xyz), ("ply", ply)):
            out[f"open3d/{name}"] = best(lambda p=path: len(o3d.io.read_point_cloud(p).points), repeat)
    except ImportError:
        missing.append("open3d")
    try:
        import laspy

        out["laspy/las"] = best(lambda: len(laspy.read(las).x), repeat)
    except ImportError:
        missing.append("laspy")
    try:
        import numpy as np

        def raw_read():
            with open(ply, "rb") as f:
                return len(np.frombuffer(f.read(), dtype=np.uint8))

        out["raw read/ply"] = best(raw_read, repeat)
    except ImportError:
        missing.append("numpy")
    print(json.dumps({"timings": {k: {"seconds": v[0], "points": v[1]} for k, v in out.items()}, "missing": missing}))


if __name__ == "__main__":
    main()
