"""Shared fixtures: the asbuilt binary under test and a runner that checks its exit status."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def asbuilt_bin():
    path = pathlib.Path(os.environ.get("ASBUILT_BIN", ROOT / "target" / "debug" / "asbuilt"))
    if not path.exists():
        pytest.fail(f"asbuilt binary not found at {path}: run `cargo build` (scripts/test does)")
    return path


@pytest.fixture
def asbuilt(asbuilt_bin):
    """Runs `asbuilt ARGS…`; fails the test with its stderr when it exits non-zero."""

    def run(*args, check=True):
        p = subprocess.run([str(asbuilt_bin), "--quiet", *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            pytest.fail(f"asbuilt {' '.join(map(str, args))} exited {p.returncode}:\n{p.stderr}")
        return p

    return run


@pytest.fixture(scope="session")
def run_out(asbuilt_bin, tmp_path_factory):
    """The output folder of `asbuilt run` on a small synthetic scan (shared by test_run and test_gltf)."""
    d = tmp_path_factory.mktemp("run")
    for args in (["synth", "--preset", "small", "--step", "0.3", "--out", d / "s"],
                 ["run", "--segmented", d / "s" / "segmented", "--out", d / "out"]):
        p = subprocess.run([str(asbuilt_bin), "--quiet", *map(str, args)], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
    return d / "out"


@pytest.fixture(scope="session")
def defects_run_out(asbuilt_bin, tmp_path_factory):
    """The output folder of `asbuilt run` on a small synthetic scan with two planted defects, in IFC4 and
    IFC 4.3 (shared by test_bcf and test_report_browser)."""
    d = tmp_path_factory.mktemp("defects")
    # Planted defects (a girder spall, a pier bulge) become findings; the sound rest of the bridge does not.
    for args in (["synth", "--preset", "small", "--step", "0.3", "--out", d / "s",
                  "--defect", "spall:girder:left:8:0.4:40", "--defect", "bulge:pier_1:left:2:0.3:30"],
                 # The synthetic scan's CRS (ETRS89 / UTM 32N): the delivery IDS asks for georeferencing.
                 ["--set", 'output.formats=["ifc4","ifc4x3"]', "run", "--epsg", "25832", "--segmented", d / "s" / "segmented", "--out", d / "out"]):
        p = subprocess.run([str(asbuilt_bin), "--quiet", *map(str, args)], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
    return d / "out"


@pytest.fixture(scope="session")
def demo_out(asbuilt_bin, tmp_path_factory):
    """The folder `asbuilt demo` wrote: the main job on its embedded default (5 M points from 8 stations), its
    files as a user gets them. ASBUILT_DEMO_OUT may name a demo folder already written (the same binary
    writes the same bytes); otherwise the demo runs here, about 100 s with the debug binary on 2 cores."""
    given = os.environ.get("ASBUILT_DEMO_OUT")
    if given:
        d = pathlib.Path(given)
        if not (d / "run.json").is_file():
            pytest.fail(f"ASBUILT_DEMO_OUT={given} holds no run.json: not a folder `asbuilt demo` wrote")
        return d
    d = tmp_path_factory.mktemp("demo") / "out"
    p = subprocess.run([str(asbuilt_bin), "--quiet", "demo", "--out", d], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return d
