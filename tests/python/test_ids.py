"""templates/ids/asbuilt-bridge.ids (IDS 1.0): valid against the IDS XSD, passed by asbuilt's IFC4 and IFC4X3
outputs in ifctester, and `asbuilt check-ids` agrees — also on a file with a property set removed, which must
fail exactly the specification that asks for it.

A specification whose ifcVersion does not list the model's schema does not apply (IDS 1.0); ifctester 0.9
computes that (`is_ifc_version`) but still marks it failed, so these tests (like check-ids) count it n/a.
"""
import json
import os
import pathlib
import subprocess
import sys

import pytest

import ifcopenshell
import ifcopenshell.api
from ifctester import ids

ROOT = pathlib.Path(__file__).resolve().parents[2]
IDS = ROOT / "templates" / "ids" / "asbuilt-bridge.ids"
ELEMENTS = ROOT / "tests" / "data" / "elements_small.json"


@pytest.fixture(scope="module")
def models(asbuilt_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("ids")
    files = {}
    for schema in ["IFC4", "IFC4X3"]:
        path = out / f"bridge_{schema}.ifc"
        subprocess.run([str(asbuilt_bin), "--quiet", "export", "--elements", str(ELEMENTS), "--out", str(path), "--schema", schema], check=True, capture_output=True)
        files[schema] = path
    return files


def check(path):
    specs = ids.open(str(IDS), validate=True)
    specs.validate(ifcopenshell.open(str(path)))
    return {s.name: (s.status if s.is_ifc_version else None) for s in specs.specifications}


def check_ids(asbuilt_bin, path):
    env = dict(os.environ, ASBUILT_PYTHON=sys.executable)
    p = subprocess.run([str(asbuilt_bin), "--quiet", "check-ids", str(path), str(IDS), "--json"], capture_output=True, text=True, env=env)
    return p.returncode, json.loads(p.stdout) if p.stdout else None, p


def test_template_is_valid_ids_and_current():
    ids.open(str(IDS), validate=True)
    # The committed file is what scripts/make_ids.py writes.
    sys.path.insert(0, str(ROOT / "scripts"))
    import make_ids

    made = pathlib.Path(os.environ.get("TMPDIR", "/tmp")) / f"asbuilt-ids-{os.getpid()}.ids"
    make_ids.build().to_xml(str(made))
    assert made.read_text() == IDS.read_text()
    made.unlink()


@pytest.mark.parametrize("schema", ["IFC4", "IFC4X3"])
def test_outputs_pass_the_template(models, schema, asbuilt_bin):
    status = check(models[schema])
    applicable = {n: s for n, s in status.items() if s is not None}
    assert all(applicable.values()), {n: s for n, s in applicable.items() if not s}
    version_specific = {"IFC4": 6, "IFC4X3": 2}[schema]
    assert len(status) - len(applicable) == version_specific
    code, result, p = check_ids(asbuilt_bin, models[schema])
    assert code == 0, p.stderr
    assert {s["name"]: s["status"] for s in result["specifications"]} == status


def test_removed_pset_fails_the_right_specification(models, asbuilt_bin, tmp_path):
    f = ifcopenshell.open(str(models["IFC4X3"]))
    beam = f.by_type("IfcBeam")[1]
    pset = next(r.RelatingPropertyDefinition for r in beam.IsDefinedBy if r.RelatingPropertyDefinition.Name == "Pset_BeamCommon")
    ifcopenshell.api.run("pset.remove_pset", f, product=beam, pset=pset)
    broken = tmp_path / "broken.ifc"
    f.write(str(broken))
    status = check(broken)
    assert [n for n, s in status.items() if s is False] == ["Girder segments (IFC4X3)"]
    code, result, p = check_ids(asbuilt_bin, broken)
    assert code == 1
    failed = [s for s in result["specifications"] if s["status"] is False]
    assert [s["name"] for s in failed] == ["Girder segments (IFC4X3)"]
    assert {r["failures"] for r in failed[0]["failed_requirements"]} == {1}
    assert all("Pset_BeamCommon" in r["requirement"] for r in failed[0]["failed_requirements"])
    assert "FAIL" in subprocess.run([str(asbuilt_bin), "check-ids", str(broken), str(IDS)], capture_output=True, text=True, env=dict(os.environ, ASBUILT_PYTHON=sys.executable)).stdout


def test_pier_outside_its_pier_part_fails_the_right_specification(models, tmp_path):
    """A pier stem moved from its PIER part into the SUBSTRUCTURE part itself fails exactly "Piers (IFC4X3)"."""
    f = ifcopenshell.open(str(models["IFC4X3"]))
    column = f.by_type("IfcColumn")[0]
    substructure = next(p for p in f.by_type("IfcBridgePart") if p.PredefinedType == "SUBSTRUCTURE")
    ifcopenshell.api.run("spatial.assign_container", f, products=[column], relating_structure=substructure)
    broken = tmp_path / "pier_moved.ifc"
    f.write(str(broken))
    status = check(broken)
    assert [n for n, s in status.items() if s is False] == ["Piers (IFC4X3)"]


def test_missing_python_is_a_clear_error(asbuilt_bin, models, tmp_path):
    env = {"PATH": str(tmp_path), "HOME": str(tmp_path)}  # no python3 on PATH, no managed environment
    p = subprocess.run([str(asbuilt_bin), "check-ids", str(models["IFC4"]), str(IDS)], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert p.returncode == 2
    assert "no python3 was found" in p.stderr
