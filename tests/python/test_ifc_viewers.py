"""The IFC and glTF files as users open them: a second IFC engine (web-ifc, the one behind most web BIM
viewers, npm, pinned in tests/js/package-lock.json) beside IfcOpenShell, and a real browser (Debian's
headless Chromium) drawing the IFC with web-ifc + three.js and the GLB with three.js.

For the sample elements, a small-preset `asbuilt run` and `asbuilt demo`, in IFC4 and IFC 4.3:
- both engines mesh every product exactly once, closed (solids), with the volume asbuilt wrote (0.1 %);
- web-ifc gives every product its style's colour: concrete grey, terrain earth, the glTF materials' colour;
- georeferencing: a real CRS or none (never 'unknown'), no height counted twice, storeys at their level;
- the terrain has no edge under 2 mm and no angle under 1°;
- a screenshot of each file shows the bridge, in its colours, upright.

The web-ifc and browser tests skip (with the reason) only when node or chromium is absent, and fail when
node is there but `npm ci` was not run in tests/js (scripts/test does both).
"""
import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import ifcopenshell
import ifcopenshell.geom
import ifcopenshell.util.element as ue
import ifcopenshell.util.shape as us

from browser import JS, NODE, chromium_installed, node_installed, read_png
from ifc_checks import validation_issues

ROOT = pathlib.Path(__file__).resolve().parents[2]
ELEMENTS = ROOT / "tests" / "data" / "elements_small.json"


def srgb(c):
    """Linear → sRGB (IEC 61966-2-1), as asbuilt writes IFC colours from the glTF materials."""
    return 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055


def run(*args):
    p = subprocess.run([str(a) for a in args], capture_output=True, text=True)
    assert p.returncode == 0, f"{' '.join(map(str, args))} exited {p.returncode}:\n{p.stderr}"
    return p


@pytest.fixture(scope="module")
def cases(asbuilt_bin, run_out, demo_out, tmp_path_factory):
    """(name, IFC4 file, IFC 4.3 file, GLB file, report of IFC4, report of IFC 4.3) for the sample elements,
    for the small-preset run (its bridge.ifc and bridge.glb; the 4.3 file exported from its elements) and for
    `asbuilt demo` (its own three files, as a user opens them)."""
    d = tmp_path_factory.mktemp("viewers")
    runs = [("sample", ELEMENTS, None, None, None), ("small run", run_out / "elements.json", run_out / "bridge.ifc", None, run_out / "bridge.glb"),
            ("demo", demo_out / "elements.json", demo_out / "bridge.ifc", demo_out / "bridge_ifc4x3.ifc", demo_out / "bridge.glb")]
    out = []
    for name, elements, ifc4, ifc43, glb in runs:
        k = d / name.replace(" ", "_")
        k.mkdir()
        run(asbuilt_bin, "--quiet", "export", "--elements", elements, "--out", k / "b4.ifc", "--out", k / "b.glb", "--report", k / "r4.json", "--epsg", "25832")
        run(asbuilt_bin, "--quiet", "export", "--elements", elements, "--out", k / "b43.ifc", "--schema", "IFC4X3", "--report", k / "r43.json", "--epsg", "25832")
        for own in (ifc4, ifc43):
            if own is not None:
                # The run's own files: the same model (same elements), the deviation results added.
                assert json.loads((k / "r4.json").read_text())["elements"][0]["global_id"] in own.read_text()
        out.append((name, ifc4 or k / "b4.ifc", ifc43 or k / "b43.ifc", glb or k / "b.glb", json.loads((k / "r4.json").read_text()), json.loads((k / "r43.json").read_text())))
    return out


# web-ifc's CIRCLE_SEGMENTS for the volume checks: a regular n-gon holds n sin(2π/n) / 2π of the circle's
# area, above 99.96 % for n = 128 (web-ifc's default, 12, gives 95.5 %: a viewer setting, not the file's).
CIRCLE_SEGMENTS = 128


def web_ifc(path, circle_segments=None):
    node_installed()
    p = subprocess.run([NODE, str(JS / "webifc.mjs"), str(path), *([str(circle_segments)] if circle_segments else [])], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def ifcopenshell_shapes(path):
    """GlobalId → list of (volume, open edge count) of the shapes IfcOpenShell's iterator makes."""
    f = ifcopenshell.open(str(path))
    s = ifcopenshell.geom.settings()
    s.set("use-world-coords", True)
    it = ifcopenshell.geom.iterator(s, f, 1)
    shapes = {}
    assert it.initialize()
    while True:
        sh = it.get()
        el = f.by_id(sh.id)
        tris = np.array(sh.geometry.faces).reshape(-1, 3)
        edges = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
        _, counts = np.unique(edges, axis=0, return_counts=True)
        shapes.setdefault(el.GlobalId, []).append((us.get_volume(sh.geometry), int((counts != 2).sum())))
        if not it.next():
            break
    return f, shapes


VOLUME_ROWS = []


@pytest.mark.parametrize("schema", ["IFC4", "IFC4X3_ADD2"])
def test_both_engines_mesh_every_product_once_closed_with_asbuilts_volume(cases, schema):
    for name, ifc4, ifc43, _, r4, r43 in cases:
        path, report = (ifc4, r4) if schema == "IFC4" else (ifc43, r43)
        assert validation_issues(path) == [], (name, schema)
        w = web_ifc(path, CIRCLE_SEGMENTS)
        assert w["schema"] == schema
        f, shapes = ifcopenshell_shapes(path)
        elements = {e["global_id"] for e in report["elements"]}
        # Besides the elements only the IFC 4.3 alignment has a shape (its axis curve), no body.
        for extra in (set(w["products"]) | set(shapes)) - elements:
            assert f.by_guid(extra).is_a("IfcAlignment"), (name, schema, extra)
        assert elements <= set(w["products"]) and elements <= set(shapes), (name, schema)
        for e in report["elements"]:
            p, s = w["products"][e["global_id"]], shapes[e["global_id"]]
            assert (p["meshes"], p["geometries"], len(s)) == (1, 1, 1), (name, schema, e["id"], "drawn more than once")
            if e["volume"] is None:
                continue  # the terrain: an open surface
            assert p["openEdges"] == 0 and s[0][1] == 0, (name, schema, e["id"], "not closed")
            assert p["volume"] == pytest.approx(e["volume"], rel=1e-3), (name, schema, e["id"], "web-ifc")
            assert s[0][0] == pytest.approx(e["volume"], rel=1e-3), (name, schema, e["id"], "IfcOpenShell")
            VOLUME_ROWS.append((name, schema, e["id"], e["volume"], p["volume"], s[0][0]))
    for row in VOLUME_ROWS:
        print("{:<10} {:<12} {:<18} asbuilt {:10.3f}  web-ifc {:10.3f}  IfcOpenShell {:10.3f} m³".format(*row))


def test_styles_come_through_web_ifc_in_the_gltf_materials_colours(cases):
    from test_gltf import glb_chunks

    for name, ifc4, ifc43, glb, r4, _ in cases:
        doc, _ = glb_chunks(glb.read_bytes())
        materials = {m["name"]: [srgb(c) for c in m["pbrMetallicRoughness"]["baseColorFactor"][:3]] for m in doc["materials"] if m["name"] in ("Concrete", "Terrain")}
        assert set(materials) == {"Concrete", "Terrain"}
        for path in (ifc4, ifc43):
            w = web_ifc(path)
            f = ifcopenshell.open(str(path))
            for e in r4["elements"]:
                want = materials["Terrain" if e["ifc_class"] == "IfcGeographicElement" else "Concrete"]
                (got,) = w["products"][e["global_id"]]["colours"]
                assert np.abs(np.array(got[:3]) - want).max() < 2e-3 and got[3] == 1, (name, path.name, e["id"], got, want)
                # Every body item is styled, and the concrete material carries the same style.
                item = f.by_guid(e["global_id"]).Representation.Representations[0].Items[0]
                assert len(item.StyledByItem) == 1
            material = f.by_type("IfcMaterial")[0]
            (mdr,) = material.HasRepresentation
            colour = mdr.Representations[0].Items[0].Styles[0].Styles[0].SurfaceColour
            assert np.abs(np.array([colour.Red, colour.Green, colour.Blue]) - materials["Concrete"]).max() < 2e-3


def test_georeference_a_real_crs_or_none_and_no_height_twice(cases, asbuilt, tmp_path):
    for name, ifc4, ifc43, _, _, _ in cases:
        for path in (ifc4, ifc43):
            text = path.read_text()
            assert "'unknown'" not in text
            f = ifcopenshell.open(str(path))
            if name == "small run" and path == ifc4:
                # The run's own file, with the default configuration (project.epsg = 0): no CRS, so no
                # IfcMapConversion; the height as the site's RefElevation.
                assert not f.by_type("IfcMapConversion") and f.by_type("IfcSite")[0].RefElevation is not None
                continue
            (conv,) = f.by_type("IfcMapConversion")
            crs = conv.TargetCRS
            assert (crs.Name, crs.Description, crs.GeodeticDatum, crs.MapProjection, crs.MapZone) == ("EPSG:25832", "ETRS89 / UTM zone 32N", "ETRS89", "UTM", "32N")
            # The height once: in the map conversion, not again as the site's RefElevation.
            assert f.by_type("IfcSite")[0].RefElevation is None
    # Without a CRS: a warning, no IfcMapConversion, the height as RefElevation, the origin in Asbuilt_Project.
    p = asbuilt("export", "--elements", ELEMENTS, "--out", tmp_path / "none.ifc", "--epsg", "0")
    assert "no coordinate reference system" in p.stderr
    assert validation_issues(tmp_path / "none.ifc") == []
    f = ifcopenshell.open(str(tmp_path / "none.ifc"))
    assert not f.by_type("IfcMapConversion") and not f.by_type("IfcProjectedCRS")
    defs = json.loads(ELEMENTS.read_text())
    project = ue.get_psets(f.by_type("IfcProject")[0])["Asbuilt_Project"]
    assert f.by_type("IfcSite")[0].RefElevation == project["LocalOriginHeight"]
    assert project["CoordinateReferenceSystem"].startswith("none")
    # The origin still puts a known vertex where it was measured (0.1 mm).
    truth = np.array(next(e for e in defs["elements"] if e["id"] == "terrain")["geometry"]["vertices"][0])
    if True:
        terrain = f.by_type("IfcGeographicElement")[0]
        coords = np.array(terrain.Representation.Representations[0].Items[0].Coordinates.CoordList)
        c, s = math.cos(project["LocalRotation"]), math.sin(project["LocalRotation"])
        world = np.stack([project["LocalOriginEastings"] + c * coords[:, 0] - s * coords[:, 1], project["LocalOriginNorthings"] + s * coords[:, 0] + c * coords[:, 1], project["LocalOriginHeight"] + coords[:, 2]], axis=1)
        assert np.abs(world - truth).max(axis=1).min() < 1e-4


def test_storeys_at_the_level_of_their_lowest_element(cases):
    import ifcopenshell.util.placement as up

    for name, ifc4, _, _, _, _ in cases:
        f = ifcopenshell.open(str(ifc4))
        s = ifcopenshell.geom.settings()
        s.set("use-world-coords", True)
        for storey in f.by_type("IfcBuildingStorey"):
            elements = ue.get_decomposition(storey)
            low = min(np.array(ifcopenshell.geom.create_shape(s, e).geometry.verts).reshape(-1, 3)[:, 2].min() for e in elements)
            assert storey.Elevation == pytest.approx(low, abs=1e-3), (name, storey.Name)
            assert up.get_local_placement(storey.ObjectPlacement)[2, 3] == pytest.approx(storey.Elevation, abs=1e-9)


def terrain_quality(path):
    f = ifcopenshell.open(str(path))
    item = f.by_type("IfcGeographicElement")[0].Representation.Representations[0].Items[0]
    v = np.array(item.Coordinates.CoordList)
    t = np.array(item.CoordIndex) - 1
    p = v[t]
    shortest = min(np.linalg.norm(p[:, k] - p[:, (k + 1) % 3], axis=1).min() for k in range(3))
    angles = []
    for k in range(3):
        a, b = p[:, (k + 1) % 3] - p[:, k], p[:, (k + 2) % 3] - p[:, k]
        cos = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        angles.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    return shortest, float(np.min(angles)), len(t)


def test_terrain_has_no_edge_under_2_mm_and_no_angle_under_1_degree(cases):
    """No terrain edge under 2 mm (Revit drops edges under 1/32 in) and no triangle angle under 1° (slivers
    shade badly and trip the same import checks): src/model/tin/ cleans the fitted TIN when it is written,
    the surface held within 0.5 mm (its Rust tests check that bound and what the plan may lose)."""
    for name, ifc4, ifc43, _, _, _ in cases:
        for path in (ifc4, ifc43):
            shortest, angle, n = terrain_quality(path)
            print(f"{name} {path.name}: {n} terrain triangles, shortest edge {shortest * 1e3:.2f} mm, smallest angle {angle:.3f}°")
            assert shortest >= 0.002, (name, path.name, shortest)
            assert angle >= 1.0, (name, path.name, angle)


def classify(img):
    """Masks of concrete pixels (grey: channels within 12 of each other, not background white) and terrain
    pixels (earth: green above red above blue by at least 4 each)."""
    r, g, b = (img[:, :, k].astype(float) for k in range(3))
    background = (r > 245) & (g > 245) & (b > 245)
    concrete = ~background & (np.maximum(np.maximum(r, g), b) - np.minimum(np.minimum(r, g), b) <= 12) & (r > 60)
    terrain = ~background & (g >= r + 4) & (r >= b + 4)
    return concrete, terrain


@pytest.mark.parametrize("kind", ["ifc4", "ifc43", "glb"])
def test_screenshot_shows_the_bridge_in_its_colours_upright(cases, kind, tmp_path):
    node_installed()
    chromium_installed()
    for name, ifc4, ifc43, glb, _, _ in cases:
        path = {"ifc4": ifc4, "ifc43": ifc43, "glb": glb}[kind]
        png = tmp_path / f"{name.replace(' ', '_')}_{kind}.png"
        p = subprocess.run([NODE, str(JS / "render.mjs"), "glb" if kind == "glb" else "ifc", str(path), str(png)], capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr
        assert json.loads(p.stdout.strip().splitlines()[-1])["meshes"] == 7 if name == "sample" else True
        img = read_png(png)
        concrete, terrain = classify(img)
        h, w = concrete.shape
        rows_c, cols_c = np.nonzero(concrete)
        rows_t, _ = np.nonzero(terrain)
        mean_c, mean_t = img[concrete].mean(axis=0), img[terrain].mean(axis=0)
        print(f"{name} {kind}: concrete {concrete.mean() * 100:.1f} % of pixels, mean sRGB {mean_c.round(1)}; terrain {terrain.mean() * 100:.1f} %, mean sRGB {mean_t.round(1)}")
        # The bridge is there: both colours cover a real share of the picture, the concrete across a third
        # of its width at least (the girder).
        assert concrete.mean() > 0.01 and terrain.mean() > 0.01, (name, kind)
        assert cols_c.max() - cols_c.min() > w / 3, (name, kind)
        # In its colours: lit concrete grey and the terrain's earth, hue kept (brightness varies with the light).
        assert np.ptp(mean_c) < 8 and mean_t[1] > mean_t[0] > mean_t[2], (name, kind, mean_c, mean_t)
        # Upright: the girder above the terrain, and the concrete's widest rows (the deck) in the top third of
        # the concrete, the piers below it.
        assert rows_c.mean() < rows_t.mean(), (name, kind)
        lo, hi = rows_c.min(), rows_c.max()
        widths = np.bincount(rows_c - lo, minlength=hi - lo + 1)
        assert np.argmax(widths) < (hi - lo) / 3, (name, kind)
