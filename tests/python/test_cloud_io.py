"""Point clouds written by asbuilt, re-read with the format's own Python clients (plyfile, laspy, numpy)."""
import numpy as np
import laspy
import plyfile
import pytest

# Projected coordinates: E ≈ 5e5, N ≈ 6.6e6 — f32 alone would lose ~0.5 m here.
RNG = np.random.default_rng(7)
PTS = np.column_stack(
    [
        512345.6789 + RNG.uniform(-60, 60, 2000),
        6612345.6789 + RNG.uniform(-15, 15, 2000),
        250.1234 + RNG.uniform(-20, 5, 2000),
    ]
).round(4)
INTENSITY = RNG.uniform(0, 1, 2000).round(3)


@pytest.fixture
def xyz_file(tmp_path):
    path = tmp_path / "scan.xyz"
    with open(path, "w") as f:
        f.write("//X Y Z Intensity\n")
        for p, i in zip(PTS, INTENSITY):
            f.write(f"{p[0]:.4f} {p[1]:.4f} {p[2]:.4f} {i:.3f}\n")
    return path


def test_ply_written_by_asbuilt_has_the_coordinates(asbuilt, xyz_file, tmp_path):
    out = tmp_path / "scan.ply"
    asbuilt("convert", xyz_file, out)
    v = plyfile.PlyData.read(str(out))["vertex"]
    got = np.column_stack([v["x"], v["y"], v["z"]])
    assert v["x"].dtype == np.float64
    assert np.abs(got - PTS).max() < 1e-4  # < 0.1 mm
    assert np.abs(v["intensity"] - INTENSITY).max() < 1e-6


@pytest.mark.parametrize("ext", ["las", "laz"])
def test_las_written_by_asbuilt_has_the_coordinates(asbuilt, xyz_file, tmp_path, ext):
    out = tmp_path / f"scan.{ext}"
    asbuilt("convert", xyz_file, out)
    las = laspy.read(str(out))
    got = np.column_stack([las.x, las.y, las.z])
    assert len(got) == len(PTS)
    assert np.abs(got - PTS).max() < 1e-4


def test_xyz_round_trip_is_exact(asbuilt, xyz_file, tmp_path):
    out = tmp_path / "copy.xyz"
    asbuilt("convert", xyz_file, out)
    got = np.loadtxt(out, comments="//")
    assert np.array_equal(got[:, :3], PTS)


def test_info_json_reports_full_projected_bounds(asbuilt, xyz_file):
    import json

    info = json.loads(asbuilt("info", "--json", xyz_file).stdout)[0]
    assert info["points"] == len(PTS)
    assert info["bounds"]["min"] == pytest.approx(PTS.min(axis=0).tolist(), abs=1e-5)
    assert info["bounds"]["max"] == pytest.approx(PTS.max(axis=0).tolist(), abs=1e-5)
    assert info["attributes"]["intensity"] is True


def test_bad_input_exits_nonzero_with_file_and_line(asbuilt, tmp_path):
    bad = tmp_path / "bad.xyz"
    bad.write_text("1 2 3\n4 5 six\n")
    p = asbuilt("convert", bad, tmp_path / "out.ply", check=False)
    assert p.returncode == 2
    assert f"{bad}:2: malformed number `six` in column 3" in p.stderr
    assert not (tmp_path / "out.ply").exists()
