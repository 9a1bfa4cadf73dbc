"""The IFC4 file of `asbuilt export`, re-read with IfcOpenShell 0.9: validation with EXPRESS rules, structure,
property sets and quantities against asbuilt's own report, determinism, geometry volumes, georeferencing.

Input: tests/data/elements_small.json (the sample bridge, kept equal to `asbuilt::model::sample` by
tests/it/ifc/). Not covered here: accuracy against `asbuilt synth` truth (needs the synthetic scans and fitting).
"""
import json
import math
import pathlib

import numpy as np
import pytest

import ifcopenshell
import ifcopenshell.geom
import ifcopenshell.guid
import ifcopenshell.util.element as ue
import ifcopenshell.util.geolocation as geo
import ifcopenshell.util.placement as up
import ifcopenshell.util.shape as us
import ifcopenshell.util.unit as uu

from ifc_checks import validation_issues

ELEMENTS = pathlib.Path(__file__).resolve().parents[1] / "data" / "elements_small.json"


def export(asbuilt, out_dir, *flags):
    out_dir.mkdir(parents=True, exist_ok=True)
    ifc, report = out_dir / "bridge.ifc", out_dir / "report.json"
    asbuilt("export", "--elements", ELEMENTS, "--out", ifc, "--report", report, *flags)
    return ifc, json.loads(report.read_text())


@pytest.fixture
def exported(asbuilt, tmp_path):
    ifc, report = export(asbuilt, tmp_path / "a")
    return ifcopenshell.open(str(ifc)), report, ifc


@pytest.fixture
def elements():
    return json.loads(ELEMENTS.read_text())


def by_guid(f, report):
    return {e["id"]: f.by_guid(e["global_id"]) for e in report["elements"]}


def test_validates_with_express_rules_without_issues(exported):
    _, _, path = exported
    assert validation_issues(path) == []


def test_counts_names_structure_and_material(exported):
    f, report, _ = exported
    assert f.schema == "IFC4"
    counts = {c: len(f.by_type(c)) for c in ["IfcBeam", "IfcColumn", "IfcFooting", "IfcGeographicElement", "IfcSite", "IfcBuilding", "IfcBuildingStorey"]}
    assert counts == {"IfcBeam": 3, "IfcColumn": 2, "IfcFooting": 1, "IfcGeographicElement": 1, "IfcSite": 1, "IfcBuilding": 1, "IfcBuildingStorey": 2}
    assert f.by_type("IfcProject")[0].Name == "Sample bridge (Brücke)"
    assert f.by_type("IfcBuilding")[0].ObjectType == "Bridge"
    assert sorted(e.Name for e in f.by_type("IfcBeam")) == ["Girder segment 1", "Girder segment 2", "Girder segment 3"]
    assert sorted(e.Name for e in f.by_type("IfcColumn")) == ["Pier 1", "Pier 2"]
    assert f.by_type("IfcFooting")[0].Name == "Foundation" and f.by_type("IfcFooting")[0].PredefinedType == "PAD_FOOTING"
    terrain = f.by_type("IfcGeographicElement")[0]
    assert (terrain.Name, terrain.PredefinedType) == ("Terrain", "TERRAIN")
    assert all(b.PredefinedType == "USERDEFINED" and b.ObjectType == "GIRDER_SEGMENT" for b in f.by_type("IfcBeam"))
    assert uu.calculate_unit_scale(f) == 1.0
    for e in report["elements"]:
        el = f.by_guid(e["global_id"])
        assert el.is_a() == e["ifc_class"] and el.Name == e["name"]
        container = ue.get_container(el)
        assert container.Name == e["container"]
        assert container.is_a() == ("IfcSite" if e["id"] == "terrain" else "IfcBuildingStorey")
        material = ue.get_material(el)
        if e["id"] == "terrain":
            assert material is None
        else:
            assert (material.Name, material.Category) == ("Concrete", "concrete")
    storeys = {s.Name: s for s in f.by_type("IfcBuildingStorey")}
    assert ue.get_aggregate(storeys["Superstructure"]).is_a("IfcBuilding")
    assert ue.get_aggregate(f.by_type("IfcBuilding")[0]).is_a("IfcSite")


def test_psets_and_quantities_read_back_equal_to_asbuilt(exported):
    f, report, _ = exported
    for e in report["elements"] + [report["project"]]:
        el = f.by_guid(e["global_id"])
        got = {name: {k: v for k, v in props.items() if k != "id"} for name, props in ue.get_psets(el).items()}
        assert got == e["property_sets"], e["id"]
        assert not any(n.startswith(("Pset_", "Qto_")) for n in got if n.startswith("Asbuilt"))
    girder = by_guid(f, report)["girder_segment_2"]
    psets = ue.get_psets(girder)
    assert psets["Pset_BeamCommon"]["Status"] == ["EXISTING"] and psets["Pset_BeamCommon"]["LoadBearing"] is True
    assert psets["Qto_BeamBaseQuantities"]["Length"] == pytest.approx(50.0, abs=1e-9)
    assert psets["Pset_ConcreteElementGeneral"]["StrengthClass"] == "C35/45"
    fit = ue.get_psets(by_guid(f, report)["girder_segment_1"])["Asbuilt_Fit"]
    assert fit["SourceFiles"] == "scans/girder.laz" and fit["SliceSpacing"] == 2.5
    assert fit["Warnings"] == "cantilever edge IP6–IP7 inferred from neighbouring slices"


def test_guids_unique_and_files_byte_identical(asbuilt, tmp_path, exported):
    f, report, path = exported
    again, _ = export(asbuilt, tmp_path / "b")
    assert again.read_bytes() == path.read_bytes()
    guids = [r.GlobalId for r in f.by_type("IfcRoot")]
    assert len(guids) == len(set(guids)) > 40
    for g in guids:
        assert len(g) == 22 and g[0] in "0123" and ifcopenshell.guid.compress(ifcopenshell.guid.expand(g)) == g


def shapes(f):
    settings = ifcopenshell.geom.settings()
    settings.set("use-world-coords", True)
    return {el.GlobalId: ifcopenshell.geom.create_shape(settings, el) for el in f.by_type("IfcElement")}


def test_every_element_tessellates_and_volumes_match(exported):
    f, report, _ = exported
    sh = shapes(f)
    assert len(sh) == 7
    for e in report["elements"]:
        geometry = sh[e["global_id"]].geometry
        assert len(geometry.faces) > 0, e["id"]
        if e["volume"] is None:
            area = us.get_area(geometry)
            assert area == pytest.approx(e["property_sets"]["Asbuilt_Fit"]["SurfaceArea"], rel=1e-6)
            continue
        volume = us.get_volume(geometry)
        assert volume == pytest.approx(e["volume"], rel=1e-3), e["id"]
        assert volume == pytest.approx(e["property_sets"][next(k for k in e["property_sets"] if k.startswith("Qto_"))]["NetVolume"], rel=1e-3)


def world_of_local(f, element, local):
    """Local body coordinates → world (placement chain, then IfcMapConversion)."""
    m = up.get_local_placement(element.ObjectPlacement)
    x, y, z, _ = m @ np.array([*local, 1.0])
    return np.array(geo.auto_xyz2enh(f, x, y, z))


def first_coordinate(element):
    item = element.Representation.Representations[0].Items[0]
    return item.Coordinates.CoordList[0]


@pytest.mark.parametrize("flags", [(), ("--align-to-girder",)])
def test_known_vertices_in_world_coordinates(asbuilt, tmp_path, elements, flags):
    path, report = export(asbuilt, tmp_path / "geo", *flags)
    f = ifcopenshell.open(str(path))
    els = by_guid(f, report)
    defs = {e["id"]: e for e in elements["elements"]}
    # IP1 of the first section of girder segment 1 and the first terrain vertex: fitted projected coordinates.
    truth = {
        "girder_segment_1": defs["girder_segment_1"]["geometry"]["sections"][0]["points"][0]["p"],
        "terrain": defs["terrain"]["geometry"]["vertices"][0],
    }
    for key in truth:
        got = world_of_local(f, els[key], first_coordinate(els[key]))
        assert np.abs(got - np.array(truth[key])).max() < 1e-4, (key, got, truth[key])
    # Pier 2 runs from its bottom extent: its first vertex is the first corner at the foundation top.
    pier = defs["pier_2"]["geometry"]
    corner = np.array(pier["sections"][0]["corners"][0]["p"])
    corner[2] = pier["axis"]["origin"][2] + pier["bottom"]["station"]
    got = world_of_local(f, els["pier_2"], first_coordinate(els["pier_2"]))
    assert np.abs(got - corner).max() < 1e-4
    # The exact cylinder: its axis at the circle centre, its base at z_min.
    footing = els["foundation_1"].Representation.Representations[0].Items[0]
    assert footing.is_a("IfcExtrudedAreaSolid") and footing.SweptArea.is_a("IfcCircleProfileDef")
    base = world_of_local(f, els["foundation_1"], footing.Position.Location.Coordinates)
    fdef = defs["foundation_1"]["geometry"]
    assert np.abs(base - np.array([*fdef["circles"][0]["centre"], fdef["z_min"]])).max() < 1e-4
    assert footing.SweptArea.Radius == fdef["circles"][0]["radius"]
    # Rotation written when asked for: the map conversion carries the girder bearing (30° from East).
    conv = f.by_type("IfcMapConversion")[0]
    angle = math.degrees(math.atan2(conv.XAxisOrdinate, conv.XAxisAbscissa))
    assert angle == pytest.approx(30.0 if flags else 0.0, abs=1e-9)
    assert conv.TargetCRS.Name == "EPSG:25832"
    # Local coordinates stay small: no placement or vertex carries the projected offset.
    for el in els.values():
        assert np.abs(up.get_local_placement(el.ObjectPlacement)[:3, 3]).max() < 1e-9


def bridge_requirements():
    """What an authority could ask of an as-built bridge model, as IDS 1.0 (ifctester)."""
    from ifctester import ids

    doc = ids.Ids(title="asbuilt as-built bridge", description="Classes, names, status, material, quantities, provenance")

    def spec(name, entity, predefined=None, container="IFCBUILDINGSTOREY"):
        s = ids.Specification(name=name, minOccurs=1, ifcVersion=["IFC4"])
        s.applicability.append(ids.Entity(name=entity, predefinedType=predefined))
        s.requirements.append(ids.PartOf(name=container, relation="IFCRELCONTAINEDINSPATIALSTRUCTURE"))
        s.requirements.append(ids.Property(propertySet="Asbuilt_Fit", baseName="PointsUsed", dataType="IFCINTEGER"))
        s.requirements.append(ids.Property(propertySet="Asbuilt_Fit", baseName="ResidualRms", dataType="IFCLENGTHMEASURE"))
        doc.specifications.append(s)
        return s

    for name, entity, pset, qto, pattern in [
        ("Girder segments", "IFCBEAM", "Pset_BeamCommon", "Qto_BeamBaseQuantities", "Girder segment [0-9]+"),
        ("Piers", "IFCCOLUMN", "Pset_ColumnCommon", "Qto_ColumnBaseQuantities", "Pier [0-9]+"),
        ("Foundations", "IFCFOOTING", "Pset_FootingCommon", "Qto_FootingBaseQuantities", "Foundation"),
    ]:
        s = spec(name, entity)
        s.requirements.append(ids.Attribute(name="Name", value=ids.Restriction(options={"pattern": pattern})))
        s.requirements.append(ids.Property(propertySet=pset, baseName="Status", value="EXISTING", dataType="IFCLABEL"))
        s.requirements.append(ids.Property(propertySet=qto, baseName="NetVolume", dataType="IFCVOLUMEMEASURE"))
        s.requirements.append(ids.Material(value="Concrete"))
    s = spec("Terrain", "IFCGEOGRAPHICELEMENT", predefined="TERRAIN", container="IFCSITE")
    s.requirements.append(ids.Attribute(name="Name", value="Terrain"))
    return doc


def test_model_meets_an_ids_of_bridge_requirements(exported, tmp_path):
    from ifctester import ids, reporter

    f, _, _ = exported
    path = tmp_path / "bridge.ids"
    bridge_requirements().to_xml(str(path))
    specs = ids.open(str(path), validate=True)  # the IDS itself is valid against the IDS 1.0 XSD
    specs.validate(f)
    report = reporter.Json(specs).report()
    failed = [(s["name"], [r["description"] for r in s["requirements"] if not r["status"]]) for s in report["specifications"] if not s["status"]]
    assert report["status"] is True, failed
    assert report["total_specifications_pass"] == 4
