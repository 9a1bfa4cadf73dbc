"""`asbuilt inspect --model` on IFC files other tools wrote (issue 19): buildingSMART's IFC 4.3 sample models,
IfcOpenShell's and Bonsai's test files (tests/data/foreign, sources and licences in tests/data/README.md),
and the same files converted to inches, feet and millimetres by IfcOpenShell's own unit conversion.

Each test meshes the file with IfcOpenShell (the reference implementation), samples points on that mesh
(seeded), moves them into map coordinates with IfcOpenShell's georeferencing helpers, runs `asbuilt inspect`
on them and asserts that every element is found, compared and within 0.5 mm RMS: asbuilt reads the same
surfaces, in the same place, in the same units. The round trip takes asbuilt's own IFC, converts it to
millimetres with IfcOpenShell's API (as a user who opened it in another tool and exported it would) and
asserts the report equals the original's to 0.1 mm (0.02 here)."""
import json
import pathlib

import ifcopenshell
import ifcopenshell.geom
import ifcopenshell.util.geolocation as geolocation
import ifcopenshell.util.unit as unit
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data" / "foreign"
ELEMENTS = ROOT / "tests" / "data" / "elements_small.json"

# file → what it exercises (the inspection classes asbuilt must give its elements)
FILES = {
    "beam-extruded-solid.ifc": "IFC 4.3, an I-shape profile extruded (IfcBeam)",
    "beam-parametric-cross-section.ifc": "IFC 4.3, parameterised profiles of every kind (I, T, L, U, C, Z, hollow)",
    "column-extruded-solid.ifc": "IFC 4.3, an extruded column",
    "wall-extruded-solid.ifc": "IFC 4.3, an IfcWall extruded from an arbitrary profile",
    "brep-model.ifc": "IFC 4.3, a faceted brep (IfcBuildingElementProxy: class 'other')",
    "csg-primitive.ifc": "IFC 4.3, a boolean result of CSG primitives",
    "mapped-shape-with-transformation.ifc": "IFC 4.3, mapped items with a transformation",
    "mapped-shape-with-multiple-items.ifc": "IFC 4.3, a mapped representation of several items",
    "linear-placement-of-signal.ifc": "IFC 4.3, signals placed along an alignment (IfcLinearPlacement), "
                                      "georeferenced (IfcMapConversion, N ≈ 4.5e6 m)",
    "revit-wall-door-column-feet.ifc": "IFC 4.3 exported by Revit 2026, in feet (a wall, a door, a column)",
    "revit-4walls1floor-mm.ifc": "IFC2X3 exported by Revit 2014, in millimetres (four walls and a slab)",
    "polygonal-faces-mm.ifc": "IFC4 in millimetres, IfcPolygonalFaceSet (IfcOpenShell's unit fixture)",
    "hello-wall.ifc": "IFC4 from Bonsai: a wall with two windows in openings",
}
# Files converted by IfcOpenShell's unit conversion before the test (the inch and foot files).
CONVERTED = [("beam-extruded-solid.ifc", "INCH"), ("mapped-shape-with-transformation.ifc", "INCH"),
             ("wall-extruded-solid.ifc", "FOOT"), ("hello-wall.ifc", "MILLIMETER")]
# Where IFClite 28.2 and IfcOpenShell 0.9 mesh differently by more than 0.5 mm (measured RMS over the sampled
# points, README "What stays unsupported"): strict, so a kernel that comes to agree fails them and is noticed.
# file → (RMS bound, mm; share of points compared within the 5 cm cut-off) as measured, and why.
DISAGREE = {
    # IFClite facets the revolution coarsely even at its finest quality: 1.13 mm RMS.
    "beam-revolved-solid.ifc": (1.5, 1.0),
    # IFClite facets IfcIndexedPolyCurve arcs (IfcArcIndex) by chords of ~16 mm sagitta: 4.1 mm RMS.
    "slab-openings.ifc": (5.0, 1.0),
    # IFClite's vertices lie on the true sections, but it steps every 0.5° of the R = 500 m arc: 2.45 mm RMS
    # over the points within 5 cm; 25 of 20000 lie farther (IfcOpenShell 0.9 also leaves this solid open).
    "sectioned-solid-horizontal.ifc": (3.0, 0.998),
}

POINTS_PER_M2 = 400
MAX_POINTS = 20000


def products(f):
    """Elements with a body IfcOpenShell meshes: what asbuilt must read (openings and spaces are no elements)."""
    return [p for p in f.by_type("IfcElement")
            if p.Representation and not p.is_a("IfcFeatureElementSubtraction")]


def sample(f, rng):
    """Points on IfcOpenShell's mesh of every element (area-weighted, seeded), in map coordinates, metres;
    and the elements' GlobalIds and tags."""
    settings = ifcopenshell.geom.settings()
    settings.set("use-world-coords", True)
    # Curves faceted to 0.05 mm, so that the reference's own chords stay far below the 0.5 mm asserted.
    settings.set("mesher-linear-deflection", 0.00005)
    settings.set("mesher-angular-deflection", 0.02)
    length = unit.calculate_unit_scale(f)  # metres per project unit
    params = geolocation.get_helmert_transformation_parameters(f)
    crs = f.by_type("IfcProjectedCRS") if f.schema != "IFC2X3" else []
    map_unit = unit.get_full_unit_name(crs[0].MapUnit) if crs and crs[0].MapUnit else None
    map_scale = unit.get_unit_scale(crs[0].MapUnit) if map_unit else length  # metres per map unit
    points, ids = [], []
    for p in products(f):
        shape = ifcopenshell.geom.create_shape(settings, p)
        v = np.array(shape.geometry.verts, dtype=float).reshape(-1, 3)  # metres, engineering frame
        t = np.array(shape.geometry.faces, dtype=int).reshape(-1, 3)
        if len(t) == 0:
            continue
        a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
        area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
        n = int(min(MAX_POINTS, max(200, area.sum() * POINTS_PER_M2)))
        k = rng.choice(len(t), size=n, p=area / area.sum())
        r1, r2 = rng.random(n), rng.random(n)
        s = np.sqrt(r1)
        q = (1 - s)[:, None] * a[k] + (s * (1 - r2))[:, None] * b[k] + (s * r2)[:, None] * c[k]
        if params:
            local = q / length  # project units, as IfcOpenShell's conversion takes them
            e, nn, h = geolocation.xyz2enh(local[:, 0], local[:, 1], local[:, 2], *params)
            q = np.column_stack([e, nn, h]) * map_scale
        points.append(q)
        ids.append(p.Tag or p.GlobalId)
    return np.vstack(points), ids


def inspect(asbuilt, model, points, tmp_path, name):
    scan = tmp_path / f"{name}.xyz"
    np.savetxt(scan, points, fmt="%.5f")
    out = tmp_path / f"{name}-inspect"
    p = asbuilt("inspect", "--model", model, "--scan", scan, "--out", out, "--cutoff", "0.05")
    return json.loads((out / "report.json").read_text()), p.stderr


def check_file(asbuilt, model, tmp_path, name, rms_mm=0.5, share=1.0):
    f = ifcopenshell.open(str(model))
    points, ids = sample(f, np.random.default_rng(19))
    report, stderr = inspect(asbuilt, model, points, tmp_path, name)
    got = {e["id"]: e for e in report["elements"]}
    assert sorted(got) == sorted(ids), f"{name}: elements {sorted(got)} vs IfcOpenShell's {sorted(ids)}\n{stderr}"
    assert report["counts"]["compared"] >= share * len(points), f"{name}: {report['counts']}\n{stderr}"
    for e in report["elements"]:
        rms = e["stats"]["all"]["rms_mm"]
        assert rms <= rms_mm, f"{name}: {e['id']} '{e['name']}' ({e['class']}) RMS {rms:.3f} mm\n{stderr}"
    return report


@pytest.mark.parametrize("name", sorted(FILES))
def test_points_on_ifcopenshell_mesh_are_within_half_a_millimetre(asbuilt, tmp_path, name):
    check_file(asbuilt, DATA / name, tmp_path, name)


@pytest.mark.parametrize("name", sorted(DISAGREE))
def test_where_the_kernels_disagree(asbuilt, tmp_path, name):
    """Read and compared, within the measured bound, and still over 0.5 mm: a kernel that comes to agree
    fails this, and the file moves to FILES."""
    rms_mm, share = DISAGREE[name]
    report = check_file(asbuilt, DATA / name, tmp_path, name, rms_mm, share)
    assert max(e["stats"]["all"]["rms_mm"] for e in report["elements"]) > 0.5


@pytest.mark.parametrize("name,target", CONVERTED)
def test_units_converted_by_ifcopenshell_read_the_same(asbuilt, tmp_path, name, target):
    converted = tmp_path / f"{target}-{name}"
    unit.convert_file_length_units(ifcopenshell.open(str(DATA / name)), target).write(str(converted))
    check_file(asbuilt, converted, tmp_path, f"{target}-{name}")


def test_classes_follow_the_entity_types(asbuilt, tmp_path):
    """Walls are compared as piers, slabs and beams as girders, anything else as 'other' under its name."""
    report = check_file(asbuilt, DATA / "hello-wall.ifc", tmp_path, "classes")
    classes = {e["name"]: e["class"] for e in report["elements"]}
    assert classes == {"Wall": "pier", "Window": "other"} or set(classes.values()) == {"pier", "other"}, classes
    assert "other" in {c["class"] for c in report["classes"]}


def test_round_trip_through_ifcopenshell_in_millimetres(asbuilt, tmp_path):
    """asbuilt's IFC, converted to millimetres by IfcOpenShell (IfcMapConversion's Scale follows), inspects
    like the original to 0.1 mm (0.02 asserted)."""
    bridge = tmp_path / "bridge.ifc"
    asbuilt("export", "--elements", ELEMENTS, "--out", bridge)
    mm = tmp_path / "bridge_mm.ifc"
    unit.convert_file_length_units(ifcopenshell.open(str(bridge)), "MILLIMETER").write(str(mm))
    assert "MILLI" in mm.read_text()
    f = ifcopenshell.open(str(bridge))
    points, _ = sample(f, np.random.default_rng(7))
    # Off the surfaces too, so that the signs and the cut-off are exercised.
    points = points + np.random.default_rng(8).normal(0, 0.01, points.shape)
    want, _ = inspect(asbuilt, bridge, points, tmp_path, "original")
    got, stderr = inspect(asbuilt, mm, points, tmp_path, "mm")
    assert got["counts"] == want["counts"], stderr
    for g, w in zip(got["elements"], want["elements"]):
        assert (g["id"], g["class"]) == (w["id"], w["class"])
        for k in ("avg_mm", "rms_mm", "min_mm", "max_mm"):
            # The issue asks 0.1 mm; measured 0.009 mm. 0.02 catches a footing whose circle is tessellated
            # anew in the file's unit (0.095 mm, the chord error of the original's polygon).
            assert abs(g["stats"]["all"][k] - w["stats"]["all"][k]) <= 0.02, (g["id"], k, g["stats"], w["stats"])
