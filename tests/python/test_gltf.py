"""The glTF 2.0 files of `asbuilt export` (.glb and embedded .gltf) through the Khronos glTF validator
(npm gltf-validator, pinned in tests/js/package.json, run by tests/js/validate.mjs): zero errors and zero
warnings, the validator's counts against the IFC report, and a deliberately broken file that it must reject.

The validator tests need node and `npm ci` in tests/js (scripts/test does it); they skip only when node itself
is absent, and fail when node is there but the validator is not installed.
"""
import json
import pathlib
import shutil
import struct
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
ELEMENTS = ROOT / "tests" / "data" / "elements_small.json"
JS = ROOT / "tests" / "js"
NODE = shutil.which("node")



@pytest.fixture(scope="module")
def validator():
    if NODE is None:
        pytest.skip("node is not installed: the Khronos glTF validator runs on node")
    if not (JS / "node_modules" / "gltf-validator" / "package.json").exists():
        pytest.fail(f"gltf-validator is not installed: run `npm ci` in {JS} (scripts/test does)")
    return JS / "validate.mjs"


def validate(validator, path):
    """The validator's report and exit status for `path`."""
    p = subprocess.run([NODE, str(validator), str(path)], capture_output=True, text=True)
    assert p.returncode in (0, 1), f"validate.mjs failed to run ({p.returncode}):\n{p.stderr}"
    return json.loads(p.stdout), p.returncode, p.stderr


def glb_chunks(data):
    _, _, length = struct.unpack_from("<4sII", data, 0)
    assert length == len(data)
    json_length, _ = struct.unpack_from("<I4s", data, 12)
    return json.loads(data[20:20 + json_length]), data[20 + json_length:]


@pytest.fixture(scope="module")
def exported(tmp_path_factory, asbuilt_bin):
    d = tmp_path_factory.mktemp("gltf")
    args = [asbuilt_bin, "--quiet", "export", "--elements", ELEMENTS, "--out", d / "bridge.glb", "--out", d / "bridge.gltf", "--report", d / "report.json"]
    p = subprocess.run(list(map(str, args)), capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return d, json.loads((d / "report.json").read_text())


@pytest.mark.parametrize("name", ["bridge.glb", "bridge.gltf"])
def test_validator_reports_no_errors_or_warnings(validator, exported, name):
    d, report = exported
    result, code, stderr = validate(validator, d / name)
    issues = result["issues"]
    assert (issues["numErrors"], issues["numWarnings"]) == (0, 0), json.dumps(issues["messages"], indent=1)
    assert code == 0, stderr
    assert issues["messages"] == [], "not even infos or hints"
    info = result["info"]
    assert info["version"] == "2.0" and info["generator"].startswith("asbuilt ")
    assert info["drawCallCount"] == len(report["elements"]) == 7
    assert info["hasDefaultScene"] and info["materialCount"] == 2
    doc = json.loads((d / "bridge.gltf").read_text())
    vertices = sum(doc["accessors"][m["primitives"][0]["attributes"]["POSITION"]]["count"] for m in doc["meshes"])
    triangles = sum(doc["accessors"][m["primitives"][0]["indices"]]["count"] for m in doc["meshes"]) // 3
    assert (info["totalVertexCount"], info["totalTriangleCount"]) == (vertices, triangles)


def test_extras_carry_the_ifc_identity(exported):
    d, report = exported
    doc, _ = glb_chunks((d / "bridge.glb").read_bytes())
    extras = {m["extras"]["id"]: m["extras"] for m in doc["meshes"]}
    for e in report["elements"]:
        x = extras[e["id"]]
        assert (x["ifcGlobalId"], x["ifcClass"], x["name"]) == (e["global_id"], e["ifc_class"], e["name"])
        assert x["propertySets"] == e["property_sets"], e["id"]
    assert doc["asset"]["extras"]["georeference"]["origin"] == report["map_conversion"][:3]
    assert doc["asset"]["extras"]["ifcProjectGlobalId"] == report["project"]["global_id"]


def test_validator_rejects_a_wrong_bound(validator, exported, tmp_path):
    """The check can fail: a POSITION max moved by 1 m is an error the validator must report."""
    d, _ = exported
    doc, rest = glb_chunks((d / "bridge.glb").read_bytes())
    doc["accessors"][0]["max"][0] += 1.0
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    body = struct.pack("<I4s", len(text), b"JSON") + text + rest
    broken = tmp_path / "broken.glb"
    broken.write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body)
    result, code, stderr = validate(validator, broken)
    assert code == 1 and "1 error(s)" in stderr
    assert [m["code"] for m in result["issues"]["messages"]] == ["ACCESSOR_MAX_MISMATCH"]


def test_run_glb_with_the_deviation_layer_validates(validator, run_out):
    """bridge.glb of `asbuilt run` holds the model only; bridge_deviation.glb beside it carries the scan as a
    POINTS layer coloured by deviation, with the colour scale in the node's extras, and the validator
    reports nothing on either."""
    for name in ["bridge.glb", "bridge_deviation.glb"]:
        result, code, stderr = validate(validator, run_out / name)
        issues = result["issues"]
        assert (issues["numErrors"], issues["numWarnings"]) == (0, 0), (name, json.dumps(issues["messages"], indent=1))
    model, _ = glb_chunks((run_out / "bridge.glb").read_bytes())
    assert all(p.get("mode", 4) == 4 for m in model["meshes"] for p in m["primitives"]), "points in the model file"
    doc, _ = glb_chunks((run_out / "bridge_deviation.glb").read_bytes())
    layer = [n for n in doc["nodes"] if n.get("name") == "Deviation (scan)"]
    assert len(layer) == 1
    prim = doc["meshes"][layer[0]["mesh"]]["primitives"][0]
    assert prim["mode"] == 0 and set(prim["attributes"]) == {"POSITION", "COLOR_0"}
    count = doc["accessors"][prim["attributes"]["POSITION"]]["count"]
    report = json.loads((run_out / "inspect" / "report.json").read_text())
    assert 0 < count <= min(200000, report["counts"]["compared"])
    scale = layer[0]["extras"]["deviationLayer"]
    assert scale["units"] == "mm" and scale["points"] == count
    assert scale["classes"]["girder"]["stops_mm"] == [-60.0, -30.0, 0.0, 30.0, 60.0]
