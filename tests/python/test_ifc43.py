"""The IFC4X3_ADD2 file of `asbuilt export --schema IFC4X3`, re-read with IfcOpenShell 0.9: validation with
EXPRESS rules, bridge spatial structure, predefined types, the terrain TIN, the girder alignment, one closed body
per girder segment, georeferencing and determinism.

Input: tests/data/elements_small.json (the sample bridge).

The girder segments are one closed tessellated 'Body' each: IfcOpenShell 0.9 meshes an
IfcSectionedSolidHorizontal open (it adds two faces, see ifc_checks; reproducer
tests/data/sectioned_solid_defect.ifc), and a second representation would be drawn too.
"""
import json
import math
import pathlib
from collections import Counter, defaultdict

import numpy as np
import pytest

import ifcopenshell
import ifcopenshell.geom
import ifcopenshell.util.element as ue
import ifcopenshell.util.geolocation as geo
import ifcopenshell.util.placement as up
import ifcopenshell.util.shape as us

from ifc_checks import axis_point, closed_volume, validation_issues

DATA = pathlib.Path(__file__).resolve().parents[1] / "data"
ELEMENTS = DATA / "elements_small.json"


def export(asbuilt, out_dir, *flags):
    out_dir.mkdir(parents=True, exist_ok=True)
    ifc, report = out_dir / "bridge43.ifc", out_dir / "report.json"
    asbuilt("export", "--elements", ELEMENTS, "--out", ifc, "--report", report, "--schema", "IFC4X3", *flags)
    return ifc, json.loads(report.read_text())


@pytest.fixture(scope="module")
def exported(asbuilt_bin, tmp_path_factory):
    import subprocess

    out = tmp_path_factory.mktemp("ifc43")
    ifc, report = out / "bridge43.ifc", out / "report.json"
    subprocess.run([str(asbuilt_bin), "--quiet", "export", "--elements", str(ELEMENTS), "--out", str(ifc), "--report", str(report), "--schema", "IFC4X3"], check=True)
    return ifcopenshell.open(str(ifc)), json.loads(report.read_text()), ifc


def test_validates_with_express_rules_without_issues(exported):
    _, _, path = exported
    assert validation_issues(path) == []


def test_bridge_structure_classes_and_predefined_types(exported):
    f, report, _ = exported
    assert f.schema_identifier == "IFC4X3_ADD2" and report["schema"] == "IFC4X3_ADD2"
    counts = {c: len(f.by_type(c)) for c in ["IfcBeam", "IfcColumn", "IfcFooting", "IfcGeographicElement", "IfcSite", "IfcBridge", "IfcBridgePart", "IfcBuilding", "IfcBuildingStorey", "IfcAlignment"]}
    assert counts == {"IfcBeam": 3, "IfcColumn": 2, "IfcFooting": 1, "IfcGeographicElement": 1, "IfcSite": 1, "IfcBridge": 1, "IfcBridgePart": 5, "IfcBuilding": 0, "IfcBuildingStorey": 0, "IfcAlignment": 1}
    bridge = f.by_type("IfcBridge")[0]
    assert bridge.PredefinedType == "GIRDER" and ue.get_aggregate(bridge).is_a("IfcSite")
    by_type = defaultdict(list)
    for p in f.by_type("IfcBridgePart"):
        by_type[p.PredefinedType].append(p)
    assert {t: len(ps) for t, ps in by_type.items()} == {"SUPERSTRUCTURE": 1, "SUBSTRUCTURE": 1, "FOUNDATION": 1, "PIER": 2}
    parts = {t: ps[0] for t, ps in by_type.items()}
    # The bridge divided vertically into superstructure, substructure and foundation; the substructure a
    # COMPLEX of one PIER part per pier, a longitudinal division.
    assert sorted(p.PredefinedType for p in ue.get_parts(bridge)) == ["FOUNDATION", "SUBSTRUCTURE", "SUPERSTRUCTURE"]
    assert all(parts[t].UsageType == "VERTICAL" and ue.get_aggregate(parts[t]) == bridge for t in ["SUPERSTRUCTURE", "SUBSTRUCTURE", "FOUNDATION"])
    assert parts["SUBSTRUCTURE"].CompositionType == "COMPLEX" and parts["SUPERSTRUCTURE"].CompositionType == "ELEMENT"
    piers = {p.Name: p for p in by_type["PIER"]}
    assert sorted(piers) == ["Pier 1", "Pier 2"]
    assert all(p.UsageType == "LONGITUDINAL" and p.CompositionType == "ELEMENT" and ue.get_aggregate(p) == parts["SUBSTRUCTURE"] for p in piers.values())
    assert {b.PredefinedType for b in f.by_type("IfcBeam")} == {"GIRDER_SEGMENT"}
    assert all(b.ObjectType is None for b in f.by_type("IfcBeam"))
    assert {c.PredefinedType for c in f.by_type("IfcColumn")} == {"PIERSTEM"}
    assert f.by_type("IfcFooting")[0].PredefinedType == "PAD_FOOTING"
    terrain = f.by_type("IfcGeographicElement")[0]
    assert terrain.PredefinedType == "TERRAIN"
    tin = terrain.Representation.Representations[0].Items[0]
    assert tin.is_a("IfcTriangulatedIrregularNetwork") and tin.Closed is False
    assert len(tin.Flags) == len(tin.CoordIndex) and set(tin.Flags) == {0}
    defs = {e["id"]: e for e in json.loads(ELEMENTS.read_text())["elements"]}
    expected = {"IfcBeam": lambda e: parts["SUPERSTRUCTURE"], "IfcFooting": lambda e: parts["FOUNDATION"], "IfcGeographicElement": lambda e: f.by_type("IfcSite")[0],
                "IfcColumn": lambda e: piers[f"Pier {defs[e['id']]['geometry']['index']}"]}
    for e in report["elements"]:
        el = f.by_guid(e["global_id"])
        assert el.is_a() == e["ifc_class"]
        assert ue.get_container(el) == expected[el.is_a()](e), e["id"]
        assert e["container"] == ue.get_container(el).Name, e["id"]
        # Every element in exactly one spatial container.
        assert len(el.ContainedInStructure) == 1, e["id"]
        assert el.Name == e["name"]
        got = {n: {k: v for k, v in p.items() if k != "id"} for n, p in ue.get_psets(el).items()}
        assert got == e["property_sets"], e["id"]
    material = ue.get_material(f.by_type("IfcColumn")[0])
    assert (material.Name, material.Category) == ("Concrete", "concrete")


def test_alignment_layout_and_geometry(exported):
    f, report, _ = exported
    al = f.by_type("IfcAlignment")[0]
    assert ue.get_aggregate(al).is_a("IfcProject")
    refs = [r for r in f.by_type("IfcRelReferencedInSpatialStructure") if al in r.RelatedElements]
    assert len(refs) == 1 and refs[0].RelatingStructure.is_a("IfcSite")
    layouts = {n.is_a(): n for rel in al.IsNestedBy for n in rel.RelatedObjects}
    assert set(layouts) == {"IfcAlignmentHorizontal", "IfcAlignmentVertical"}
    h = [s.DesignParameters for rel in layouts["IfcAlignmentHorizontal"].IsNestedBy for s in rel.RelatedObjects]
    v = [s.DesignParameters for rel in layouts["IfcAlignmentVertical"].IsNestedBy for s in rel.RelatedObjects]
    assert [s.PredefinedType for s in h] == ["LINE", "LINE"] and h[-1].SegmentLength == 0.0
    assert h[0].SegmentLength == pytest.approx(130.0, abs=1e-6)  # the sample girder: 130 m
    assert math.degrees(h[0].StartDirection) == pytest.approx(30.0, abs=1e-6)  # bearing 30° from East, no rotation
    assert [s.PredefinedType for s in v] == ["CONSTANTGRADIENT"] * 4 and v[-1].HorizontalLength == 0.0
    assert [s.HorizontalLength for s in v[:-1]] == pytest.approx([40.0, 50.0, 40.0], abs=1e-6)
    # The sample crown is level at 267.7 m: every gradient 0, the height in local coordinates 267.7 − origin.
    origin_h = f.by_type("IfcMapConversion")[0].OrthogonalHeight
    assert all(abs(s.StartGradient) < 1e-9 for s in v)
    assert all(s.StartHeight + origin_h == pytest.approx(267.7, abs=1e-6) for s in v)
    # The geometric axis is the gradient curve over the plan composite curve, and it tessellates.
    axis = next(r for r in al.Representation.Representations if r.RepresentationIdentifier == "Axis")
    curve = axis.Items[0]
    assert curve.is_a("IfcGradientCurve") and curve.BaseCurve.is_a("IfcCompositeCurve")
    settings = ifcopenshell.geom.settings()
    shape = ifcopenshell.geom.create_shape(settings, curve)
    pts = np.array(shape.verts).reshape(-1, 3)
    plan_length = np.linalg.norm(pts[:, :2].max(0) - pts[:, :2].min(0))
    assert plan_length == pytest.approx(130.0, abs=1e-3)
    assert np.allclose(pts[:, 2] + origin_h, 267.7, atol=1e-6)


def check_girder_bodies(f, report=None):
    """Every girder segment has exactly one representation, its closed tessellated 'Body' (a second one,
    the sections swept along the alignment, was meshed too by IfcOpenShell and web-ifc: drawn twice), and
    IfcOpenShell meshes it closed with the volume written. Returns (name, m³) per segment."""
    settings = ifcopenshell.geom.settings()
    volumes = {e["global_id"]: e["volume"] for e in report["elements"]} if report else {}
    rows = []
    for beam in f.by_type("IfcBeam"):
        reps = beam.Representation.Representations
        assert [(r.RepresentationIdentifier, r.RepresentationType) for r in reps] == [("Body", "Tessellation")]
        tess = ifcopenshell.geom.create_shape(settings, reps[0].Items[0])
        vt, removed = closed_volume(tess)
        assert removed == 0 and vt == pytest.approx(volumes.get(beam.GlobalId, vt), rel=1e-6)
        rows.append((beam.Name, vt))
    assert not f.by_type("IfcSectionedSolidHorizontal")
    return rows


def test_every_girder_has_one_closed_body(exported):
    f, report, _ = exported
    rows = check_girder_bodies(f, report)
    assert len(rows) == 3


def test_sweep_defect_reproducer_is_repaired_exactly():
    """The minimal file: a 1 m × 1 m square swept 50 m along x from x = 10. IfcOpenShell's raw signed volume is
    50 m³ once the defect is fixed, 56.833 m³ (= 50 + (10 + 10.5)/3) with it; the repaired volume is 50 either way."""
    f = ifcopenshell.open(str(DATA / "sectioned_solid_defect.ifc"))
    shape = ifcopenshell.geom.create_shape(ifcopenshell.geom.settings(), f.by_type("IfcSectionedSolidHorizontal")[0])
    raw = us.get_volume(shape)
    volume, removed = closed_volume(shape)
    print(f"IfcOpenShell {ifcopenshell.version}: raw {raw:.4f} m³, repaired {volume:.4f} m³, {removed} triangles removed")
    assert volume == pytest.approx(50.0, abs=1e-9)
    assert (raw, removed) == (pytest.approx(50.0, abs=1e-9), 0) or (raw, removed) == (pytest.approx(50.0 + 20.5 / 3, abs=1e-9), 4)


def test_known_vertex_georeferenced_within_a_tenth_of_a_millimetre(exported):
    f, report, _ = exported
    defs = {e["id"]: e for e in json.loads(ELEMENTS.read_text())["elements"]}
    els = {e["id"]: f.by_guid(e["global_id"]) for e in report["elements"]}
    for key, truth in [("girder_segment_1", defs["girder_segment_1"]["geometry"]["sections"][0]["points"][0]["p"]), ("terrain", defs["terrain"]["geometry"]["vertices"][0])]:
        el = els[key]
        local = el.Representation.Representations[0].Items[0].Coordinates.CoordList[0]
        x, y, z, _ = up.get_local_placement(el.ObjectPlacement) @ np.array([*local, 1.0])
        got = np.array(geo.auto_xyz2enh(f, x, y, z))
        assert np.abs(got - np.array(truth)).max() < 1e-4, (key, got, truth)
    conv = f.by_type("IfcMapConversion")[0]
    assert conv.TargetCRS.is_a("IfcProjectedCRS") and conv.TargetCRS.Name == "EPSG:25832"


def test_byte_identical_across_runs(asbuilt, tmp_path, exported):
    _, _, path = exported
    again, _ = export(asbuilt, tmp_path / "b")
    assert again.read_bytes() == path.read_bytes()
