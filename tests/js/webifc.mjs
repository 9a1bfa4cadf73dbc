// Reads an IFC file with web-ifc (npm, pinned in package.json): the geometry engine behind most web BIM
// viewers, a second reader beside IfcOpenShell. Usage: node tests/js/webifc.mjs FILE.ifc [CIRCLE_SEGMENTS]
// CIRCLE_SEGMENTS is web-ifc's loader setting for how finely a circle profile (a cylindrical footing's
// IfcCircleProfileDef) is cut; web-ifc's default (12) draws a polygon up to 5 % smaller than the circle.
// Prints JSON on stdout: per product (by GlobalId) the number of meshes web-ifc made, the placed
// geometries, their volume (signed, from the triangles, world frame), the number of edges not shared by
// exactly two triangles (0 = closed), the colours web-ifc gives them (RGBA 0..1), and the world bounds.
// Exits 2 when the file cannot be read.
import { readFile } from "node:fs/promises";
import * as WebIFC from "web-ifc";

const file = process.argv[2];
const circleSegments = process.argv[3] ? Number(process.argv[3]) : undefined;
if (!file) {
  console.error("usage: node webifc.mjs FILE.ifc");
  process.exit(2);
}

/** Column-major 4×4 `m` applied to point `p`. */
function apply(m, p) {
  return [0, 1, 2].map((r) => m[r] * p[0] + m[4 + r] * p[1] + m[8 + r] * p[2] + m[12 + r]);
}

try {
  const api = new WebIFC.IfcAPI();
  await api.Init();
  const bytes = new Uint8Array(await readFile(file));
  // COORDINATE_TO_ORIGIN off: asbuilt already keeps its geometry near the local origin.
  const model = api.OpenModel(bytes, { COORDINATE_TO_ORIGIN: false, ...(circleSegments ? { CIRCLE_SEGMENTS: circleSegments } : {}) });
  const products = {};
  api.StreamAllMeshes(model, (mesh) => {
    const line = api.GetLine(model, mesh.expressID);
    const gid = line.GlobalId?.value ?? String(mesh.expressID);
    const p = (products[gid] ??= { type: api.GetNameFromTypeCode(line.type), name: line.Name?.value ?? null, meshes: 0, geometries: 0, volume: 0, openEdges: 0, colours: [], min: [Infinity, Infinity, Infinity], max: [-Infinity, -Infinity, -Infinity] });
    p.meshes += 1;
    const n = mesh.geometries.size();
    for (let g = 0; g < n; g++) {
      const placed = mesh.geometries.get(g);
      const geom = api.GetGeometry(model, placed.geometryExpressID);
      const verts = api.GetVertexArray(geom.GetVertexData(), geom.GetVertexDataSize());
      const index = api.GetIndexArray(geom.GetIndexData(), geom.GetIndexDataSize());
      const m = placed.flatTransformation;
      const pts = [];
      for (let k = 0; k < verts.length; k += 6) pts.push(apply(m, [verts[k], verts[k + 1], verts[k + 2]]));
      // web-ifc splits vertices per face (for normals): weld by position (0.01 mm) to count shared edges.
      const key = (q) => q.map((x) => Math.round(x * 1e5)).join(",");
      const ids = new Map();
      const weld = pts.map((q) => {
        const k = key(q);
        if (!ids.has(k)) ids.set(k, ids.size);
        return ids.get(k);
      });
      const edges = new Map();
      let vol = 0;
      for (let t = 0; t < index.length; t += 3) {
        const [a, b, c] = [pts[index[t]], pts[index[t + 1]], pts[index[t + 2]]];
        vol += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6;
        const w = [weld[index[t]], weld[index[t + 1]], weld[index[t + 2]]];
        for (let e = 0; e < 3; e++) {
          const [u, v] = [w[e], w[(e + 1) % 3]];
          const k = u < v ? `${u},${v}` : `${v},${u}`;
          edges.set(k, (edges.get(k) ?? 0) + 1);
        }
      }
      for (const q of pts) for (let k = 0; k < 3; k++) { p.min[k] = Math.min(p.min[k], q[k]); p.max[k] = Math.max(p.max[k], q[k]); }
      p.volume += vol;
      p.openEdges += [...edges.values()].filter((c) => c !== 2).length;
      p.geometries += 1;
      const c = placed.color;
      p.colours.push([c.x, c.y, c.z, c.w]);
      geom.delete();
    }
  });
  console.log(JSON.stringify({ schema: api.GetModelSchema(model), products }, null, 1));
  api.CloseModel(model);
} catch (e) {
  console.error(`${file}: ${e?.stack ?? e}`);
  process.exit(2);
}
