"""The USDA layer of `asbuilt export`, opened with usd-core (pxr): stage metadata, prim paths, mesh extents
equal to USD's own computation and to the bounds the glTF exporter wrote, GlobalIds and property sets equal to
the IFC report, volumes from the USD topology, the UsdValidation validators, determinism.

Input: tests/data/elements_small.json. usd-core 26.11 no longer ships UsdUtils.ComplianceChecker: its rules
live on as UsdValidation validators (StageMetadataChecker, EncapsulationChecker, ...), which run here.
"""
import json
import pathlib
import struct

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom, UsdUtils, UsdValidation

ELEMENTS = pathlib.Path(__file__).resolve().parents[1] / "data" / "elements_small.json"

PATHS = [
    "/Bridge",
    "/Bridge/Superstructure",
    "/Bridge/Superstructure/girder_segment_1",
    "/Bridge/Superstructure/girder_segment_2",
    "/Bridge/Superstructure/girder_segment_3",
    "/Bridge/Substructure",
    "/Bridge/Substructure/pier_1",
    "/Bridge/Substructure/pier_2",
    "/Bridge/Substructure/foundation_1",
    "/Bridge/Terrain",
    "/Bridge/Terrain/terrain",
]


def export(asbuilt, out_dir):
    out_dir.mkdir(parents=True, exist_ok=True)
    usda, glb, report = out_dir / "bridge.usda", out_dir / "bridge.glb", out_dir / "report.json"
    asbuilt("export", "--elements", ELEMENTS, "--out", usda, "--out", glb, "--report", report)
    return usda, glb, json.loads(report.read_text())


@pytest.fixture
def exported(asbuilt, tmp_path):
    usda, glb, report = export(asbuilt, tmp_path / "a")
    stage = Usd.Stage.Open(str(usda))
    assert stage, f"usd-core cannot open {usda}"
    return stage, report, usda, glb


def meshes(stage):
    return {p.GetName(): UsdGeom.Mesh(p) for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)}


def glb_json(path):
    """The JSON chunk of a GLB file."""
    data = path.read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert (magic, version, length) == (b"glTF", 2, len(data))
    chunk_length, chunk_type = struct.unpack_from("<I4s", data, 12)
    assert chunk_type == b"JSON"
    return json.loads(data[20:20 + chunk_length])


def test_stage_metadata_and_prim_paths(exported):
    stage, report, _, _ = exported
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert stage.GetDefaultPrim().GetPath() == "/Bridge"
    assert [str(p.GetPath()) for p in stage.Traverse()] == PATHS
    assert [p.GetTypeName() for p in stage.Traverse()] == ["Xform", "Xform", *["Mesh"] * 3, "Xform", *["Mesh"] * 3, "Xform", "Mesh"]
    root = stage.GetPrimAtPath("/Bridge")
    assert root.GetDisplayName() == "Sample bridge (Brücke)"
    assert Usd.ModelAPI(root).GetKind() == "component"
    assert root.GetAttribute("asbuilt:origin").Get() == Gf.Vec3d(*report["map_conversion"][:3])
    assert root.GetAttribute("asbuilt:crs").Get() == report["crs"] == "EPSG:25832"
    assert root.GetAttribute("asbuilt:ifcProjectGlobalId").Get() == report["project"]["global_id"]
    assert len(meshes(stage)) == len(report["elements"]) == 7


def test_mesh_extents_equal_usd_and_gltf_bounds(exported):
    stage, report, _, glb = exported
    gltf = glb_json(glb)
    by_name = {m["extras"]["id"]: m for m in gltf["meshes"]}
    for name, mesh in meshes(stage).items():
        extent = np.array(mesh.GetExtentAttr().Get(), dtype=np.float32)
        points = mesh.GetPointsAttr().Get()
        computed = np.array(UsdGeom.PointBased.ComputeExtent(points), dtype=np.float32)
        assert np.array_equal(extent, computed), name
        assert np.array_equal(extent, np.array([np.min(points, axis=0), np.max(points, axis=0)], dtype=np.float32)), name
        # The glTF exporter's POSITION bounds, turned back from Y-up: model (x, y, z) = glTF (x, -z, y).
        acc = gltf["accessors"][by_name[name]["primitives"][0]["attributes"]["POSITION"]]
        lo, hi = np.array(acc["min"], dtype=np.float32), np.array(acc["max"], dtype=np.float32)
        z_up = np.array([[lo[0], -hi[2], lo[1]], [hi[0], -lo[2], hi[1]]], dtype=np.float32)
        assert np.array_equal(extent, z_up), name
        assert np.abs(extent).max() < 100.0, "local coordinates near the origin"
        # No transforms anywhere: the world bound is the authored extent.
        box = UsdGeom.BBoxCache(Usd.TimeCode.Default(), [UsdGeom.Tokens.default_]).ComputeWorldBound(mesh.GetPrim()).ComputeAlignedRange()
        assert np.allclose([box.GetMin(), box.GetMax()], extent, atol=1e-5), name


def attributes(prim):
    """The asbuilt:<set>:<property> custom attributes as {set: {property: value}}."""
    sets = {}
    for a in prim.GetAttributes():
        parts = a.GetName().split(":")
        if len(parts) == 3 and parts[0] == "asbuilt":
            assert a.IsCustom(), a.GetName()
            v = a.Get()
            sets.setdefault(parts[1], {})[parts[2]] = list(v) if a.GetTypeName() == "string[]" else v
    return sets


def test_guids_and_properties_equal_the_ifc_report(exported):
    stage, report, _, _ = exported
    ms = meshes(stage)
    for e in report["elements"]:
        prim = ms[e["id"]].GetPrim()
        assert prim.GetAttribute("asbuilt:ifcGlobalId").Get() == e["global_id"]
        assert prim.GetAttribute("asbuilt:ifcClass").Get() == e["ifc_class"]
        assert prim.GetDisplayName() == e["name"] == prim.GetAttribute("asbuilt:name").Get()
        assert attributes(prim) == e["property_sets"], e["id"]
    girder = ms["girder_segment_2"].GetPrim()
    assert girder.GetAttribute("asbuilt:Pset_BeamCommon:LoadBearing").GetTypeName() == "bool"
    assert girder.GetAttribute("asbuilt:Asbuilt_Fit:PointsUsed").GetTypeName() == "int64"
    assert girder.GetAttribute("asbuilt:Qto_BeamBaseQuantities:Length").Get() == pytest.approx(50.0, abs=1e-9)


def triangles(mesh):
    counts = np.array(mesh.GetFaceVertexCountsAttr().Get())
    assert (counts == 3).all()
    points = np.array(mesh.GetPointsAttr().Get(), dtype=np.float64)
    return points[np.array(mesh.GetFaceVertexIndicesAttr().Get()).reshape(-1, 3)]


def test_topology_gives_the_ifc_volumes_and_areas(exported):
    stage, report, _, _ = exported
    ms = meshes(stage)
    for e in report["elements"]:
        mesh = ms[e["id"]]
        assert mesh.GetOrientationAttr().Get() == UsdGeom.Tokens.rightHanded
        assert mesh.GetSubdivisionSchemeAttr().Get() == UsdGeom.Tokens.none
        t = triangles(mesh)
        a, b, c = t[:, 0], t[:, 1], t[:, 2]
        if e["volume"] is None:
            area = np.linalg.norm(np.cross(b - a, c - a), axis=1).sum() / 2
            assert area == pytest.approx(e["property_sets"]["Asbuilt_Fit"]["SurfaceArea"], rel=1e-6)
            assert mesh.GetDoubleSidedAttr().Get() is True
            continue
        # Divergence theorem: positive only when every face winds counter-clockwise seen from outside.
        volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6
        if e["representation"] == "SweptSolid":
            # An exact cylinder in IFC; here its tessellation, inscribed within 1 mm (the model's sagitta).
            assert e["volume"] * (1 - 1e-3) < volume < e["volume"], e["id"]
        else:
            assert volume == pytest.approx(e["volume"], rel=1e-6), e["id"]
        assert mesh.GetDoubleSidedAttr().Get() is False


def test_usd_validators_report_no_errors(exported):
    stage, _, usda, _ = exported
    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    assert len(validators) > 10
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    assert [(str(e.GetType()), e.GetIdentifier(), e.GetMessage()) for e in errors] == []
    if hasattr(UsdUtils, "ComplianceChecker"):  # older usd-core releases
        checker = UsdUtils.ComplianceChecker()
        checker.CheckCompliance(str(usda))
        assert checker.GetErrors() == [] and checker.GetFailedChecks() == []


def test_files_are_byte_identical(asbuilt, tmp_path, exported):
    _, _, usda, glb = exported
    again, again_glb, _ = export(asbuilt, tmp_path / "b")
    assert again.read_bytes() == usda.read_bytes()
    assert again_glb.read_bytes() == glb.read_bytes()
