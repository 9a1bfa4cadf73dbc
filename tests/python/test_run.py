"""`asbuilt run` on a synthetic scan (the `run_out` fixture of conftest.py): the IFC it writes validates and
carries the deviation results."""
import json

import pytest

import ifcopenshell
import ifcopenshell.util.element as ue
import ifcopenshell.validate


def test_run_ifc_validates_with_express_rules(run_out):
    log = ifcopenshell.validate.json_logger()
    ifcopenshell.validate.validate(str(run_out / "bridge.ifc"), log, express_rules=True)
    assert log.statements == []


def test_deviation_psets_equal_the_inspection_report(run_out):
    report = json.loads((run_out / "inspect" / "report.json").read_text())
    f = ifcopenshell.open(str(run_out / "bridge.ifc"))
    by_name = {e.Name: ue.get_psets(e) for e in f.by_type("IfcElement")}
    checked = 0
    for el in report["elements"]:
        stats = el["stats"].get("structural") or el["stats"].get("all")
        if not stats:
            continue
        psets = by_name[el["name"]]
        dev = psets["Asbuilt_Deviation"]
        assert dev["PointsCompared"] == stats["count"]
        assert dev["RmsDeviation"] == pytest.approx(stats["rms_mm"] / 1e3, abs=1e-9)
        assert dev["MeanDeviation"] == pytest.approx(stats["avg_mm"] / 1e3, abs=1e-9)
        assert dev["InToleranceShare"] == pytest.approx(stats["in_tol_pct"] / 100, abs=1e-9)
        assert dev["Tolerance"] == pytest.approx(el["tolerance_mm"] / 1e3)
        checked += 1
    assert checked >= 4
