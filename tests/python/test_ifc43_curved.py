"""IFC4X3 export of girders curved in plan: the sample bridge's elements bent onto circles of 300 m (turning
left) and 1000 m (turning right), and left straight, as hand-built element files. The horizontal layout must
be one CIRCULARARC of that radius (one LINE for the straight girder), the alignment as IfcOpenShell evaluates
it must pass through every section centre, the file must validate, and every girder segment's swept solid
must hold its tessellated body's volume.

Tolerance for the alignment through the section centres: 1 mm. The sections are exact (built on the circle),
so the fit itself is exact to rounding; what is left is IfcOpenShell's evaluation of the curve segments and
our placement of the arc, whose errors would show at this scale long before they reach the 10 mm plan
tolerance of the fit (alignment.rs PLAN_TOLERANCE) or the ±20 mm deviation tolerances the inspection uses.
"""
import json
import math
import pathlib

import numpy as np
import pytest

import ifcopenshell
import ifcopenshell.geom
import ifcopenshell.util.geolocation as geo

from ifc_checks import axis_point, validation_issues
from test_ifc43 import check_girder_bodies

ELEMENTS = pathlib.Path(__file__).resolve().parents[1] / "data" / "elements_small.json"


def bend(elements, radius, straight=0.0):
    """The elements with every girder, pier and foundation point moved onto a circle of signed `radius`
    (positive turns left) that starts tangent to the straight girder `straight` m after its first section: a
    point `u` along and `v` left of the straight axis goes to the circle's point `u − straight` along, `v`
    towards its left normal (points before that stay)."""
    girder = elements["elements"][0]["geometry"]["axis"]
    d = np.array(girder["direction"][:2])
    o = np.array(girder["origin"][:2]) + straight * d
    h0 = math.atan2(d[1], d[0])

    def move(p):
        q = np.array(p[:2]) - o
        u, v = q @ d, q @ np.array([-d[1], d[0]])
        if u <= 0.0:
            return list(p), h0
        h = h0 + u / radius
        c = o + radius * np.array([math.sin(h) - math.sin(h0), -math.cos(h) + math.cos(h0)])
        return [*(c + v * np.array([-math.sin(h), math.cos(h)])), *p[2:]], h

    for e in elements["elements"]:
        g = e["geometry"]
        for s in g.get("sections", []):
            for pt in s.get("points", []) + s.get("corners", []):
                pt["p"] = move(pt["p"])[0]
        for c in g.get("circles", []):
            c["centre"] = move(c["centre"])[0]
        if g["kind"] == "girder_segment":
            origin, h = move(g["axis"]["origin"])
            g["axis"] = {"origin": origin, "direction": [math.cos(h), math.sin(h), 0.0]}
    return elements


@pytest.fixture(scope="module", params=[(300.0, 0.0), (-1000.0, 0.0), (None, 0.0), (300.0, 50.0)], ids=["R300-left", "R1000-right", "straight", "line-then-R300"])
def curved(request, asbuilt_bin, tmp_path_factory):
    import subprocess

    radius, straight = request.param
    elements = json.loads(ELEMENTS.read_text())
    if radius is not None:
        elements = bend(elements, radius, straight)
    out = tmp_path_factory.mktemp("curved")
    src, ifc, report = out / "elements.json", out / "bridge43.ifc", out / "report.json"
    src.write_text(json.dumps(elements))
    p = subprocess.run([str(asbuilt_bin), "--quiet", "export", "--elements", str(src), "--out", str(ifc), "--report", str(report), "--schema", "IFC4X3"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return (radius, straight), elements, ifcopenshell.open(str(ifc)), json.loads(report.read_text()), ifc


def test_validates_with_express_rules_without_issues(curved):
    assert validation_issues(curved[4]) == []


def test_horizontal_layout_is_one_arc_of_the_radius(curved):
    (radius, straight), _, f, report, _ = curved
    layout = f.by_type("IfcAlignmentHorizontal")[0]
    h = [s.DesignParameters for rel in layout.IsNestedBy for s in rel.RelatedObjects]
    plan = f.by_type("IfcCompositeCurve")[0].Segments
    assert len(plan) == len(h) - 1 and h[-1].SegmentLength == 0.0
    # The girder centroids: the sample's 130 m of straight girder, bent without stretching its centre line.
    assert sum(s.SegmentLength for s in h) == pytest.approx(130.0, abs=0.05 if straight else 1e-3)
    if radius is None:
        assert [s.PredefinedType for s in h] == ["LINE", "LINE"]
        assert report["alignment"]["plan_residual"] < 1e-6
        return
    arc = h[-2]
    kinds = ["CIRCULARARC", "LINE"] if not straight else ["LINE", "CIRCULARARC", "LINE"]
    assert [s.PredefinedType for s in h] == kinds
    assert arc.StartRadiusOfCurvature == pytest.approx(radius, rel=1e-6 if not straight else 5e-3) and arc.EndRadiusOfCurvature == arc.StartRadiusOfCurvature
    assert plan[-1].ParentCurve.is_a("IfcCircle") and plan[-1].ParentCurve.Radius == pytest.approx(abs(radius), rel=5e-3)
    if straight:
        # The sections either side of the tangent point are fitted by separate pieces: within the plan tolerance.
        assert h[0].SegmentLength == pytest.approx(straight, abs=2.5) and report["alignment"]["plan_residual"] <= 0.01
    else:
        assert report["alignment"]["plan_residual"] < 1e-6


def test_alignment_passes_through_every_section_centre(curved):
    """The 3D alignment curve, tessellated by IfcOpenShell and put in world coordinates, passes through each
    girder section's centroid in plan and its crown in height (the girders are single tessellated bodies
    now, so the curve is measured against the fitted sections themselves)."""
    (radius, straight), elements, f, report, _ = curved
    settings = ifcopenshell.geom.settings()
    axis = f.by_type("IfcAlignment")[0].Representation.Representations[0].Items[0]
    local = np.array(ifcopenshell.geom.create_shape(settings, axis).verts).reshape(-1, 3)
    curve = np.array([geo.auto_xyz2enh(f, *p) for p in local])
    # Densify the polyline so the nearest vertex is within millimetres of the nearest curve point.
    dense = np.concatenate([a + (b - a) * t for a, b in zip(curve[:-1], curve[1:]) for t in [np.linspace(0, 1, 200, endpoint=False)[:, None]]] + [curve[-1:]])
    worst_plan = worst_height = 0.0
    for e in elements["elements"]:
        if e["geometry"]["kind"] != "girder_segment":
            continue
        for section in e["geometry"]["sections"]:
            pts = np.array([p["p"] for p in section["points"]])
            centre = pts[:, :2].mean(axis=0)
            k = np.argmin(np.linalg.norm(dense[:, :2] - centre, axis=1))
            worst_plan = max(worst_plan, float(np.linalg.norm(dense[k, :2] - centre)))
            worst_height = max(worst_height, abs(float(dense[k, 2] - pts[:, 2].max())))
    print(f"radius {radius}, straight {straight} m first: largest plan distance of the evaluated alignment from a section centroid {worst_plan:.2e} m, from a crown {worst_height:.2e} m")
    # Straight-then-arc: the pieces are fitted within PLAN_TOLERANCE, so the centres are that close.
    assert worst_plan < (1e-3 if not straight else report["alignment"]["plan_residual"] + 1e-3) and worst_height < 1e-3


def test_curved_girders_have_one_closed_body_each(curved):
    rows = check_girder_bodies(curved[2], curved[3])
    assert len(rows) == 3
