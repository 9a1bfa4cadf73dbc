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
