"""The deviation report as an inspector opens it: inspect/report.html of `asbuilt demo` (5 M points, a sound
bridge) and of a small-preset run with two planted defects (so it has clusters and findings), each opened
from its file in Debian's headless Chromium (tests/js/report.mjs):
- it asks for nothing outside the file, and logs no error;
- the summary comes first, with a verdict per class;
- the 3D view draws the bridge: a pixel test on its canvas finds the scan's deviation colours and the
  model's grey across the picture;
- clicking a flag shows its cluster's largest gap, as report.json has it (the run with defects);
- it opens in under 3 s (navigation start to the 3D view's first finished frame) and is under 50 MB.
"""
import json
import subprocess

import numpy as np
import pytest

from browser import JS, NODE, chromium_installed, node_installed, read_png

LOAD_LIMIT_MS = 3000
SIZE_LIMIT = 50 * 1024 * 1024


@pytest.mark.parametrize("run", ["demo", "defects"])
def test_report_opens_offline_draws_the_bridge_and_flags_its_clusters(run, request, tmp_path):
    node_installed()
    chromium_installed()
    out = request.getfixturevalue({"demo": "demo_out", "defects": "defects_run_out"}[run])
    page = out / "inspect" / "report.html"
    report = json.loads((out / "inspect" / "report.json").read_text())
    # The planted defects make clusters (the demo's may hold a few small ones on the terrain).
    assert report["clusters"] or run != "defects"
    p = subprocess.run([NODE, str(JS / "report.mjs"), str(page), str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout.strip().splitlines()[-1])
    size = page.stat().st_size
    print(f"{run}: report.html {size / 1e6:.1f} MB, 3D view ready {got['loadMs']:.0f} ms after navigation start ({got['wallMs']} ms from goto to ready)")
    assert got["refused"] == [] and got["errors"] == [] and got["console"] == [], got
    # The page's own clock, navigation start to the 3D view's first frame: what opening the file costs. The
    # wall clock around it adds the driver's round trips and whatever else loads the machine (printed only).
    assert got["viewer"] and got["loadMs"] < LOAD_LIMIT_MS and size < SIZE_LIMIT, (got, size)

    html = page.read_text()
    assert html.index('id="summary"') < html.index('id="view3d"') < html.index('id="appendix"')

    # The canvas: mostly drawn on (not the white background), the scan's palette green and the model's grey
    # both there, the green spread over a third of the width at least (the bridge, not a speck).
    img = read_png(tmp_path / "view3d.png").astype(int)
    r, g, b = img[:, :, 0], img[:, :, 1], img[:, :, 2]
    drawn = ~((r > 245) & (g > 245) & (b > 245))
    green = (g > r + 60) & (g > b + 60)
    grey = drawn & (np.maximum(np.maximum(r, g), b) - np.minimum(np.minimum(r, g), b) < 16)
    cols = np.nonzero(green)[1]
    print(f"canvas: {drawn.mean() * 100:.1f} % drawn, {green.mean() * 100:.1f} % deviation green, {grey.mean() * 100:.1f} % grey")
    assert drawn.mean() > 0.2 and green.mean() > 0.02 and grey.mean() > 0.005, (drawn.mean(), green.mean(), grey.mean())
    assert cols.max() - cols.min() > img.shape[1] / 3

    if not report["clusters"]:
        assert got.get("flag") is None, got["flag"]  # no cluster, no flag
        return
    # The flag clicked is a cluster's: the panel shows that cluster's largest gap, as report.json has it.
    flag = got["flag"]
    n = int(flag["label"].split()[0].lstrip("#"))
    gap = report["clusters"][n - 1]["max_gap_mm"]
    assert f"{gap:+.1f} mm" in flag["info"] and report["clusters"][n - 1]["element"] in flag["info"], flag
