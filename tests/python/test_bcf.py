"""BCF findings of `asbuilt run` (findings.bcf, 3.0) and `asbuilt bcf --version 2.1|3.0` on a small synthetic
bridge: every file of the archive validates against schemas/bcf/<version>/*.xsd (xmlschema), the archive
opens with bcf-client, there is one topic per finding of report.json (never per raw cluster), each topic
selects the IFC element of its finding (same GlobalId in the IFC, read with IfcOpenShell) and carries the
report's numbers, the viewpoint looks at the finding in the IFC's local coordinates, snapshots are PNGs, and the archive is byte-identical across runs.
"""
import json
import pathlib
import subprocess
import sys
import zipfile

import numpy as np
import pytest
import xmlschema

import ifcopenshell
import ifcopenshell.util.geolocation as geo
from bcf import bcfxml

ROOT = pathlib.Path(__file__).resolve().parents[2]
XSD = ROOT / "schemas" / "bcf"
KIND = {"bcf.version": "version", "extensions.xml": "extensions", "markup.bcf": "markup", "viewpoint.bcfv": "visinfo"}


@pytest.fixture(scope="module")
def run_out(defects_run_out):
    return defects_run_out


def bcf(asbuilt_bin, out, model, path, version, check=True):
    p = subprocess.run([str(asbuilt_bin), "--quiet", "bcf", "--report", out / "inspect" / "report.json", "--model", model, "--out", path, "--version", version], capture_output=True, text=True)
    if check:
        assert p.returncode == 0, p.stderr
    return p


def archives(asbuilt_bin, run_out, tmp_path):
    yield "3.0", run_out / "findings.bcf", run_out / "bridge.ifc"
    for version in ["3.0", "2.1"]:
        path = tmp_path / f"findings{version}.bcf"
        bcf(asbuilt_bin, run_out, run_out / "bridge_ifc4x3.ifc", path, version)
        yield version, path, run_out / "bridge_ifc4x3.ifc"


def validate_archive(version, path):
    """Every XML file of the archive against schemas/bcf/<version>; snapshots are PNGs. Returns the files checked."""
    schemas = {k: xmlschema.XMLSchema(str(XSD / version / f"{k}.xsd")) for k in set(KIND.values()) if (XSD / version / f"{k}.xsd").exists()}
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        assert names[0] == "bcf.version"
        checked = 0
        for name in names:
            kind = KIND.get(name.split("/")[-1])
            if kind:
                text = z.read(name).decode()
                schemas[kind].validate(text)
                checked += 1
                # Also within the stricter limits of the 2.1-era official visinfo (README): 45–60° field of view.
                if kind == "visinfo":
                    fov = float(text.split("<FieldOfView>")[1].split("<")[0])
                    assert 45.0 <= fov <= 60.0
            elif name.endswith("snapshot.png"):
                assert z.read(name)[:8] == b"\x89PNG\r\n\x1a\n"
    return checked


def test_archives_validate_against_the_xsds(asbuilt_bin, run_out, tmp_path):
    for version, path, _ in archives(asbuilt_bin, run_out, tmp_path):
        assert validate_archive(version, path) >= 3
    # The schemas are not vacuous: a markup without its Title is refused.
    with zipfile.ZipFile(run_out / "findings.bcf") as z:
        markup = z.read(next(n for n in z.namelist() if n.endswith("markup.bcf"))).decode()
    bad = markup.replace(markup[markup.index("<Title>"):markup.index("</Title>") + 8], "")
    assert not xmlschema.XMLSchema(str(XSD / "3.0" / "markup.xsd")).is_valid(bad)


def test_opens_with_bcf_client_one_topic_per_finding_on_the_ifc_elements(asbuilt_bin, run_out, tmp_path):
    report = json.loads((run_out / "inspect" / "report.json").read_text())
    clusters = report["findings"]
    assert len(clusters) >= 2
    for version, path, model in archives(asbuilt_bin, run_out, tmp_path):
        f = ifcopenshell.open(str(model))
        by_tag = {e.Tag: e for e in f.by_type("IfcElement")}
        with bcfxml.load(str(path)) as b:
            assert b.version.version_id == version
            topics = list(b.topics.values())
            assert len(topics) == len(clusters)
            titles = [t.topic.title for t in topics]
            for rank, c in enumerate(clusters, 1):
                element = by_tag[c["element"]]
                (topic,) = [t for t in topics if t.topic.description.startswith(f"Finding {rank} of {len(clusters)}: ")]
                assert c["rank"] == rank
                assert c["element"] in topic.topic.title and f"{c['area_m2']:.2f} m²" in topic.topic.title
                for key in ["depth_mm", "mean_mm", "max_mm"]:
                    assert f"{c[key]:+.1f} mm" in topic.topic.description
                assert f"Area {c['area_m2']:.2f} m²" in topic.topic.description and c["region"] in topic.topic.description
                (vp,) = topic.viewpoints.values()
                guids = [comp.ifc_guid for comp in vp.visualization_info.components.selection.component]
                assert guids == [element.GlobalId]
                header = topic.header.files.file[0] if version == "3.0" else topic.header.file[0]
                assert header.ifc_project == f.by_type("IfcProject")[0].GlobalId
                assert header.filename == model.name
                # The camera looks at the cluster: its centre lies on the view ray (local coordinates).
                cam = vp.visualization_info.perspective_camera
                eye = np.array([cam.camera_view_point.x, cam.camera_view_point.y, cam.camera_view_point.z])
                d = np.array([cam.camera_direction.x, cam.camera_direction.y, cam.camera_direction.z])
                centre = np.array(geo.auto_enh2xyz(f, *c["centre"]))
                to = centre - eye
                assert np.linalg.norm(np.cross(to, d)) / np.linalg.norm(to) < 1e-6 and to @ d > 0
            assert len({t.topic.guid for t in topics}) == len(clusters)


def test_many_clusters_validate_and_open(asbuilt_bin, run_out, tmp_path):
    """A bridge with many findings: the report's findings repeated (shifted 1 cm per repeat) to 60 topics;
    both versions validate file by file and open with bcf-client with one topic per finding."""
    report = json.loads((run_out / "inspect" / "report.json").read_text())
    base = report["findings"]
    clusters = []
    for k in range(60):
        c = json.loads(json.dumps(base[k % len(base)]))
        shift = 0.01 * (k // len(base))
        for key in ["centre", "min", "max", "max_at"]:
            c[key] = [c[key][0] + shift, c[key][1] + shift, c[key][2]]
        c["points"] += k
        c["rank"] = k + 1
        clusters.append(c)
    report["findings"] = clusters
    many = tmp_path / "many.json"
    many.write_text(json.dumps(report))
    for version in ["3.0", "2.1"]:
        path = tmp_path / f"many{version}.bcf"
        p = subprocess.run([str(asbuilt_bin), "--quiet", "bcf", "--report", many, "--model", run_out / "bridge_ifc4x3.ifc", "--out", path, "--version", version], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        assert validate_archive(version, path) == 2 * 60 + 1 + (version == "3.0")
        with bcfxml.load(str(path)) as b:
            topics = list(b.topics.values())
            assert len(topics) == 60 and len({t.topic.guid for t in topics}) == 60


def extra_topics(asbuilt_bin, run_out, tmp_path, name, report, element, title, centre):
    """Writes `report` (the findings plus one topic of another kind, titled `title`…, on `element`), then the
    BCF of each version from it, and checks each with `extra_topic`; returns the extra topic of each."""
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(report))
    model = run_out / "bridge_ifc4x3.ifc"
    f = ifcopenshell.open(str(model))
    guid = {e.Tag: e.GlobalId for e in f.by_type("IfcElement")}[element]
    return [extra_topic(asbuilt_bin, path, model, tmp_path / f"{name}{version}.bcf", version, len(report["findings"]),
                        title, f, guid, centre) for version in ["3.0", "2.1"]]


def extra_topic(asbuilt_bin, report, model, out, version, findings, title, f, guid, centre):
    """Writes the BCF of `report` (the findings plus one topic of another kind, titled `title`…), checks it
    validates and opens, that the extra topic is first, of high priority, selects `guid` and looks at
    `centre` (world E, N, H), and returns it."""
    p = subprocess.run([str(asbuilt_bin), "--quiet", "bcf", "--report", report, "--model", model, "--out", out, "--version", version], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert validate_archive(version, out) == 2 * (findings + 1) + 1 + (version == "3.0")
    with bcfxml.load(str(out)) as bx:
        topics = list(bx.topics.values())
        assert len(topics) == findings + 1
        (extra,) = [t for t in topics if t.topic.title.startswith(title)]
        assert extra.topic.priority == "High"
        (vp,) = extra.viewpoints.values()
        assert [c.ifc_guid for c in vp.visualization_info.components.selection.component] == [guid]
        cam = vp.visualization_info.perspective_camera
        eye = np.array([cam.camera_view_point.x, cam.camera_view_point.y, cam.camera_view_point.z])
        d = np.array([cam.camera_direction.x, cam.camera_direction.y, cam.camera_direction.z])
        to = np.array(geo.auto_enh2xyz(f, *centre)) - eye
        assert np.linalg.norm(np.cross(to, d)) / np.linalg.norm(to) < 1e-6 and to @ d > 0
    if version == "2.1":
        with zipfile.ZipFile(out) as z:
            (markup,) = [z.read(n).decode() for n in z.namelist() if n.endswith("markup.bcf") and title.encode() in z.read(n)]
        assert "<Index>1</Index>" in markup
    return extra


def test_a_railing_gap_is_a_topic_of_its_own_first_on_the_girder(asbuilt_bin, run_out, tmp_path):
    """A missing stretch of railing (report.json `railing_gaps`; here one added along the left deck edge of
    the report's girder) is the archive's first topic, of high priority, selecting the girder the railing
    stands on and looking at the gap; both versions validate and open with bcf-client, and the findings'
    topics follow unchanged."""
    report = json.loads((run_out / "inspect" / "report.json").read_text())
    girder = next(e for e in report["elements"] if e["class"] == "girder")
    f0 = report["findings"][0]
    a, b = [f0["centre"][0] - 1.0, f0["centre"][1], f0["min"][2]], [f0["centre"][0] + 1.0, f0["centre"][1], f0["min"][2]]
    centre = [(a[k] + b[k]) / 2 for k in range(3)]
    report["railing_gaps"] = [{"side": "left", "region": "left railing, chainage 20.0–22.0 m", "from_chainage": 20.0,
                               "to_chainage": 22.0, "length_m": 2.0, "deck_edge_seen_pct": 100.0,
                               "from": a, "to": b, "centre": centre}]
    for rail in extra_topics(asbuilt_bin, run_out, tmp_path, "railing", report, girder["id"],
                             "Missing railing: left railing, chainage 20.0–22.0 m", centre):
        assert "2.00 m long" in rail.topic.description


def test_a_pier_clear_of_the_soffit_is_a_topic_of_its_own_on_the_pier(asbuilt_bin, run_out, tmp_path):
    """A pier standing clear of the soffit (report.json `pier_tops` with `clear`; here the first pier's entry
    made so: 30 mm on two sides) is a topic of its own after the railing gaps and before the findings, of high
    priority, selecting that pier and looking at its top; it opens with bcf-client in both versions."""
    report = json.loads((run_out / "inspect" / "report.json").read_text())
    assert report["pier_tops"] and not any(t["clear"] for t in report["pier_tops"]), report["pier_tops"]
    top = report["pier_tops"][0]
    top.update(gap_mm=30.0, clear=True, sides=[
        {"face": "end face", "gap_mm": 30.0, "face_returns": 900, "soffit_returns": 600, "slot_returns": 20, "judged": True},
        {"face": "left side", "gap_mm": 29.0, "face_returns": 300, "soffit_returns": 200, "slot_returns": 8, "judged": True}])
    for pier in extra_topics(asbuilt_bin, run_out, tmp_path, "pier", report, top["element"],
                             "Pier clear of the soffit: ", top["centre"]):
        assert "30 mm clear of the soffit" in pier.topic.description
        assert "end face 30 mm, left side 29 mm" in pier.topic.description


def test_byte_identical_and_model_mismatch_refused(asbuilt_bin, run_out, tmp_path):
    a, b = tmp_path / "a.bcf", tmp_path / "b.bcf"
    for p in (a, b):
        bcf(asbuilt_bin, run_out, run_out / "bridge.ifc", p, "3.0")
    assert a.read_bytes() == b.read_bytes()
    # A model of another bridge does not have the finding elements: refused with a clear message.
    other = tmp_path / "other.ifc"
    subprocess.run([str(asbuilt_bin), "--quiet", "export", "--elements", ROOT / "tests" / "data" / "elements_small.json", "--out", other], check=True)
    p = bcf(asbuilt_bin, run_out, other, tmp_path / "c.bcf", "3.0", check=False)
    assert p.returncode == 2 and "is not in the model" in p.stderr
    assert not (tmp_path / "c.bcf").exists()


def test_xsds_are_current():
    sys.path.insert(0, str(ROOT / "scripts"))
    import bcf_xsd

    import tempfile

    made = pathlib.Path(tempfile.mkdtemp())
    bcf_xsd.main(made)
    for f in sorted(XSD.glob("*/*.xsd")):
        assert (made / f.parent.name / f.name).read_text() == f.read_text(), f


def test_run_ifc4x3_of_the_synthetic_bridge(run_out):
    """The IFC4X3 file `run` writes for a scanned (synthetic) bridge: valid with rules, its tolerance and
    deviation sets present, and it meets the delivery IDS including the deviation specification."""
    import ifcopenshell.util.element as ue
    from ifc_checks import validation_issues
    from ifctester import ids

    path = run_out / "bridge_ifc4x3.ifc"
    assert validation_issues(path) == []
    f = ifcopenshell.open(str(path))
    report = json.loads((run_out / "inspect" / "report.json").read_text())
    tol = {e["id"]: e["tolerance_mm"] / 1e3 for e in report["elements"]}
    checked = 0
    for el in f.by_type("IfcElement"):
        psets = ue.get_psets(el)
        if "Asbuilt_Deviation" in psets:
            assert psets["Pset_Tolerance"]["OverallTolerance"] == pytest.approx(tol[el.Tag])
            checked += 1
    assert checked >= 4
    assert len(f.by_type("IfcAlignment")) == 1 and all(len(b.Representation.Representations) == 1 for b in f.by_type("IfcBeam"))
    # One closed body per fitted girder segment.
    from test_ifc43 import check_girder_bodies

    assert len(check_girder_bodies(f)) == len(f.by_type("IfcBeam")) >= 1
    specs = ids.open(str(ROOT / "templates" / "ids" / "asbuilt-bridge.ids"))
    specs.validate(f)
    status = {s.name: s.status for s in specs.specifications if s.is_ifc_version}
    assert all(status.values()), status
    deviation = next(s for s in specs.specifications if s.name == "Deviation results")
    assert len(deviation.applicable_entities) == checked
