// Renders a model file in headless Chromium as a web viewer would, and saves a screenshot:
//   node tests/js/render.mjs ifc FILE.ifc OUT.png   (web-ifc + three.js)
//   node tests/js/render.mjs glb FILE.glb OUT.png   (three.js GLTFLoader)
// Everything is served from local files through Playwright's request routing (a made-up origin that never
// reaches the network): the page, three.js and web-ifc from tests/js/node_modules (pinned in
// package-lock.json), the model file, in Chromium as browser.mjs starts it. The camera looks across the
// bridge (perpendicular to its longer horizontal extent) from 8° above the horizon, framed on the
// structure (terrain left out of the framing), +Y up. Prints a JSON line: the number of meshes drawn and the framing box. Exits 2 on
// failure.
import { readFile } from "node:fs/promises";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { withPage } from "./browser.mjs";

const [kind, file, out] = process.argv.slice(2);
if (!["ifc", "glb"].includes(kind) || !file || !out) {
  console.error("usage: node render.mjs ifc|glb FILE OUT.png");
  process.exit(2);
}
const here = path.dirname(fileURLToPath(import.meta.url));
const modules = path.join(here, "node_modules");
const ORIGIN = "http://asbuilt.invalid";

const PAGE = `<!doctype html><html><head><meta charset="utf-8">
<style>html,body{margin:0;background:#fff}canvas{display:block}</style>
<script type="importmap">{"imports":{"three":"/three/build/three.module.js","three/addons/":"/three/examples/jsm/","web-ifc":"/web-ifc/web-ifc-api.js"}}</script>
</head><body><script type="module">
import * as THREE from "three";
const W = 960, H = 540;
const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
renderer.setSize(W, H);
renderer.setClearColor(0xffffff, 1);
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.add(new THREE.AmbientLight(0xffffff, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.4);
scene.add(sun);
const structure = new THREE.Box3();
let meshes = 0;
async function loadIfc() {
  const WebIFC = await import("web-ifc");
  const api = new WebIFC.IfcAPI();
  api.SetWasmPath("/web-ifc/", true);
  await api.Init();
  const bytes = new Uint8Array(await (await fetch("/model")).arrayBuffer());
  const model = api.OpenModel(bytes, { COORDINATE_TO_ORIGIN: false });
  api.StreamAllMeshes(model, (mesh) => {
    const terrain = api.GetLineType(model, mesh.expressID) === WebIFC.IFCGEOGRAPHICELEMENT;
    for (let g = 0; g < mesh.geometries.size(); g++) {
      const placed = mesh.geometries.get(g);
      const geom = api.GetGeometry(model, placed.geometryExpressID);
      const v = api.GetVertexArray(geom.GetVertexData(), geom.GetVertexDataSize());
      const index = api.GetIndexArray(geom.GetIndexData(), geom.GetIndexDataSize());
      const pos = new Float32Array(v.length / 2), nor = new Float32Array(v.length / 2);
      for (let k = 0, j = 0; k < v.length; k += 6, j += 3) {
        pos.set([v[k], v[k + 1], v[k + 2]], j);
        nor.set([v[k + 3], v[k + 4], v[k + 5]], j);
      }
      const bg = new THREE.BufferGeometry();
      bg.setAttribute("position", new THREE.BufferAttribute(pos, 3));
      bg.setAttribute("normal", new THREE.BufferAttribute(nor, 3));
      bg.setIndex(new THREE.BufferAttribute(new Uint32Array(index), 1));
      const c = placed.color;
      // IFC colours are display (sRGB) values.
      const colour = new THREE.Color().setRGB(c.x, c.y, c.z, THREE.SRGBColorSpace);
      const m = new THREE.Mesh(bg, new THREE.MeshLambertMaterial({ color: colour, side: THREE.DoubleSide }));
      m.matrixAutoUpdate = false;
      m.matrix.fromArray(placed.flatTransformation);
      scene.add(m);
      m.updateMatrixWorld(true);
      if (!terrain) structure.expandByObject(m);
      meshes++;
      geom.delete();
    }
  });
}
async function loadGlb() {
  const { GLTFLoader } = await import("three/addons/loaders/GLTFLoader.js");
  const gltf = await new GLTFLoader().loadAsync("/model");
  scene.add(gltf.scene);
  gltf.scene.updateMatrixWorld(true);
  gltf.scene.traverse((o) => {
    if (!o.isMesh) return;
    // Lambert like the IFC page, so both are lit alike; the glTF material's colour and sidedness kept.
    o.material = new THREE.MeshLambertMaterial({ color: o.material.color, side: o.material.side });
    meshes++;
    let p = o.parent, terrain = false;
    for (; p; p = p.parent) if (p.name === "Terrain") terrain = true;
    if (!terrain) structure.expandByObject(o);
  });
}
try {
  await (location.hash === "#ifc" ? loadIfc() : loadGlb());
  const size = structure.getSize(new THREE.Vector3()), centre = structure.getCenter(new THREE.Vector3());
  // Look across the longer horizontal extent (x or z in three's Y-up frame).
  const across = size.x >= size.z ? new THREE.Vector3(0, 0, 1) : new THREE.Vector3(1, 0, 0);
  const long = Math.max(size.x, size.z), fov = 40;
  const camera = new THREE.PerspectiveCamera(fov, W / H, 0.1, 1e5);
  const dist = (long / 2) / Math.tan((fov / 2) * Math.PI / 180) / (W / H) * 1.25 + Math.min(size.x, size.z) / 2;
  const up = Math.sin(8 * Math.PI / 180);
  camera.position.copy(centre).addScaledVector(across, dist * Math.cos(8 * Math.PI / 180)).add(new THREE.Vector3(0, dist * up, 0));
  camera.up.set(0, 1, 0);
  camera.lookAt(centre);
  sun.position.copy(camera.position).add(new THREE.Vector3(0, dist, 0));
  renderer.render(scene, camera);
  window.rendered = { meshes, min: structure.min.toArray(), max: structure.max.toArray() };
} catch (e) {
  window.rendered = { error: String(e && e.stack || e) };
}
</script></body></html>`;

/** The local file behind a URL path, and its content type. */
function local(pathname) {
  const types = { ".js": "text/javascript", ".wasm": "application/wasm", ".html": "text/html" };
  if (pathname === "/model") return [path.resolve(file), "application/octet-stream"];
  for (const pkg of ["three", "web-ifc"]) {
    if (pathname.startsWith(`/${pkg}/`)) {
      const p = path.resolve(modules, pkg, pathname.slice(pkg.length + 2));
      if (!p.startsWith(path.join(modules, pkg))) return null;
      return [p, types[path.extname(p)] ?? "application/octet-stream"];
    }
  }
  return null;
}

try {
  await withPage({ width: 960, height: 540 }, async (page, { errors }) => {
    await page.route("**/*", async (route) => {
      const url = new URL(route.request().url());
      if (url.origin !== ORIGIN) return route.abort();
      if (url.pathname === "/index.html") return route.fulfill({ status: 200, contentType: "text/html", body: PAGE });
      const hit = local(url.pathname);
      if (!hit) return route.fulfill({ status: 404, body: "not found" });
      try {
        return route.fulfill({ status: 200, contentType: hit[1], body: await readFile(hit[0]) });
      } catch {
        return route.fulfill({ status: 404, body: "not found" });
      }
    });
    await page.goto(`${ORIGIN}/index.html#${kind}`);
    await page.waitForFunction(() => window.rendered !== undefined, null, { timeout: 120000 });
    const rendered = await page.evaluate(() => window.rendered);
    if (rendered.error || errors.length) throw new Error(rendered.error ?? errors.join("\n"));
    await page.locator("canvas").screenshot({ path: out });
    console.log(JSON.stringify(rendered));
  });
} catch (e) {
  console.error(`${file}: ${e?.stack ?? e}`);
  process.exitCode = 2;
}
