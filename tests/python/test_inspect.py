"""`asbuilt inspect` output re-read with plyfile / laspy: the deviation PLY's `scalar_deviation` property as
CloudCompare would see it, consistent with report.json."""
import json
import pathlib

import laspy
import numpy as np
import plyfile

ROOT = pathlib.Path(__file__).resolve().parents[2]
ELEMENTS = ROOT / "tests" / "data" / "elements_small.json"
# Mid-span of the sample bridge's girder axis at the crown (asbuilt::model::sample::MID).
MID = np.array([512345.6789, 6612345.4321, 267.7])


def test_deviation_ply_carries_the_signed_distance(asbuilt, tmp_path):
    rng = np.random.default_rng(3)
    pts = (MID + rng.uniform([-4, -4, -1.5], [4, 4, 1.5], (3000, 3))).round(4)
    scan = tmp_path / "scan.xyz"
    np.savetxt(scan, pts, fmt="%.4f")
    out = tmp_path / "inspect"
    asbuilt("inspect", "--model", ELEMENTS, "--scan", scan, "--out", out)
    report = json.loads((out / "report.json").read_text())

    v = plyfile.PlyData.read(str(out / "deviation.ply"))["vertex"]
    names = [p.name for p in v.properties]
    assert "scalar_deviation" in names, names
    dev = v["scalar_deviation"]
    assert dev.dtype == np.float32
    assert np.abs(np.column_stack([v["x"], v["y"], v["z"]]) - pts).max() < 1e-4
    compared = np.isfinite(dev)
    assert compared.sum() == report["counts"]["compared"] > 0
    assert (~compared).sum() == report["counts"]["not_compared"] > 0
    assert np.abs(dev[compared]).max() <= report["parameters"]["cutoff_m"] + 1e-6
    stats = report["bridge_stats"]["all"]
    assert abs(dev[compared].astype(np.float64).mean() * 1000 - stats["avg_mm"]) < 1e-3
    assert abs(dev[compared].min() * 1000 - stats["min_mm"]) < 1e-3
    # Not compared points are grey; compared ones coloured.
    rgb = np.column_stack([v["red"], v["green"], v["blue"]])
    assert (rgb[~compared] == 160).all()
    assert not (rgb[compared] == 160).all(axis=1).any()

    las = laspy.read(str(out / "deviation.las"))
    assert len(las.points) == len(pts)
    # The deviation as LAS 1.4 extra bytes: a float32 dimension `deviation`, equal to the PLY value per
    # point (NaN where not compared).
    assert "deviation" in list(las.point_format.extra_dimension_names)
    las_dev = np.asarray(las["deviation"])
    assert las_dev.dtype == np.float32
    np.testing.assert_array_equal(las_dev, dev)
    assert (np.column_stack([las.red, las.green, las.blue])[~compared] == 160 * 257).all()
