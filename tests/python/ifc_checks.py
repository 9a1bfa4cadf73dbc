"""Checks shared by the IFC tests: EXPRESS validation, the closed volume of IfcOpenShell's tessellation of an
IfcSectionedSolidHorizontal, and points of the alignment as IfcOpenShell evaluates them.

IfcOpenShell 0.9.0 and 0.9.0.post1 (the pinned version) tessellate IfcSectionedSolidHorizontal into a shell
with two extra faces: besides the correct caps (first section reversed, last section) they add the first two
loft sections again, both facing along the directrix — a second start cap of the opposite orientation, and a
stray cap inside the solid at the first interpolation step (0.5 m in, function-step-param). The shell is then
not closed, and its signed volume moves with the position: a 1 m × 1 m square swept 50 m along x gives
50.17 / 56.83 / 43.50 m³ starting at x = 0 / 10 / −10, i.e. the true 50 m³ plus (x₀ + x₁)·A/3 of the two
extra faces. 0.8.5 closes the shell correctly (50.000 m³ at every position) but places the sweep wrongly (the
same bar comes out at x 20…70, y 9.5…60.5), so no published version is right; the minimal reproducer is
tests/data/sectioned_solid_defect.ifc. `closed_volume` removes exactly those faces — after asserting they are
what the defect makes: planar, one cap's twin and one cap inside — and asserts the rest is a closed,
consistently oriented 2-manifold before it measures the volume, so nothing else can be papered over.
"""
from collections import defaultdict

import numpy as np

import ifcopenshell.geom
import ifcopenshell.validate


def validation_issues(path):
    """IfcOpenShell's validation with EXPRESS rules: the list of issues (empty for a clean file)."""
    log = ifcopenshell.validate.json_logger()
    ifcopenshell.validate.validate(str(path), log, express_rules=True)
    return log.statements


def _mesh(shape):
    v = np.array(shape.verts, dtype=float).reshape(-1, 3)
    t = np.array(shape.faces, dtype=np.int64).reshape(-1, 3)
    # Weld coincident vertices (0.01 mm) so that faces added separately share their corners.
    _, inverse = np.unique(np.round(v / 1e-5).astype(np.int64), axis=0, return_inverse=True)
    first = np.zeros(inverse.max() + 1, dtype=np.int64)
    first[inverse[::-1]] = np.arange(len(v))[::-1]
    t = inverse.reshape(-1)[t]
    t = t[(t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])]
    return v[first], t


def _edges(tri):
    a, b, c = (int(x) for x in tri)
    return [(a, b), (b, c), (c, a)]


def _planar(v, tris, tol=1e-6):
    pts = v[np.unique(np.array(tris).reshape(-1))]
    centred = pts - pts.mean(0)
    return np.linalg.svd(centred, compute_uv=False)[-1] <= tol * max(1.0, np.abs(centred).max())


def _closed_and_oriented(tris):
    directed = defaultdict(int)
    for tri in tris:
        for e in _edges(tri):
            directed[e] += 1
    return all(n == 1 and directed.get((b, a)) == 1 for (a, b), n in directed.items())


def closed_volume(shape):
    """Volume of an IfcOpenShell tessellation of a solid and the number of triangles removed as the 0.9
    sweep defect (0 for a shell that is closed as it comes)."""
    v, t = _mesh(shape)
    tris = [tuple(int(x) for x in tri) for tri in t]
    if not _closed_and_oriented(tris):
        tris = _remove_sweep_defect(v, tris)
    assert _closed_and_oriented(tris), "not a closed, consistently oriented shell"
    a, b, c = (v[np.array(tris)[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0), len(t) - len(tris)


def _remove_sweep_defect(v, tris):
    # 1. The start cap twice, in both orientations: triangles on the same corners.
    by_corners = defaultdict(list)
    for k, tri in enumerate(tris):
        by_corners[frozenset(tri)].append(k)
    twins = [ks for ks in by_corners.values() if len(ks) > 1]
    assert twins and all(len(ks) == 2 for ks in twins), "expected the start cap doubled"
    twin_ids = {k for ks in twins for k in ks}
    assert _planar(v, [tris[k] for k in twin_ids]), "the doubled faces are not one planar cap"
    rest = [k for k in range(len(tris)) if k not in twin_ids]
    # 2. The stray cap: with the twins out, the only faces joined to the walls by edges of three faces.
    incidence = defaultdict(list)
    for k in rest:
        for a, b in _edges(tris[k]):
            incidence[frozenset((a, b))].append(k)
    parent = {k: k for k in rest}

    def root(k):
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for ks in incidence.values():
        if len(ks) == 2:
            parent[root(ks[0])] = root(ks[1])
    components = defaultdict(list)
    for k in rest:
        components[root(k)].append(k)
    excess = {k for ks in incidence.values() if len(ks) == 3 for k in ks}

    def inner_cap(c):
        # Planar, every edge shared by two of its own faces or (its rim) by the walls too.
        counts = {len(incidence[frozenset(e)]) for k in c for e in _edges(tris[k])}
        return bool(excess & set(c)) and counts <= {2, 3} and _planar(v, [tris[k] for k in c])

    stray = [c for c in components.values() if inner_cap(c)]
    assert len(stray) == 1, f"expected one stray cap, found {len(stray)}"
    kept = [tris[k] for k in rest if k not in set(stray[0])]
    # 3. One copy of the start cap: the orientation whose edges the walls run the other way.
    outside = {e for tri in kept for e in _edges(tri)}
    reference = np.cross(*(v[list(tris[twins[0][0]])][1:] - v[tris[twins[0][0]][0]]))
    copies = defaultdict(list)
    for k in twin_ids:
        tri = tris[k]
        n = np.cross(v[tri[1]] - v[tri[0]], v[tri[2]] - v[tri[0]])
        copies[bool(n @ reference > 0)].append(tri)

    def matches(copy):
        shared = [(a, b) for tri in copy for (a, b) in _edges(tri) if (a, b) in outside or (b, a) in outside]
        return bool(shared) and all((b, a) in outside for a, b in shared)

    fits = [c for c in copies.values() if matches(c)]
    assert len(fits) == 1, "no single cap orientation matches the walls"
    return kept + fits[0]


def axis_point(settings, placement):
    """The point IfcOpenShell evaluates for an IfcAxis2PlacementLinear (on its basis curve)."""
    m = np.array(ifcopenshell.geom.create_shape(settings, placement).matrix).reshape(4, 4, order="F")
    return m[:3, 3]
