// Validates a glTF / GLB file with the Khronos glTF validator (npm gltf-validator, pinned in package.json).
// Usage: node tests/js/validate.mjs FILE
// Prints the validator's JSON report on stdout; exits 1 when it reports any error or warning (infos and
// hints are printed but allowed), 2 when the file cannot be read or is not glTF at all.
import { readFile } from "node:fs/promises";
import path from "node:path";
import validator from "gltf-validator";

const file = process.argv[2];
if (!file) {
  console.error("usage: node validate.mjs FILE.glb|FILE.gltf");
  process.exit(2);
}

/** Loads external buffers / images next to the file (a .gltf may reference them; a .glb has none). */
const externalResourceFunction = (uri) => readFile(path.resolve(path.dirname(file), decodeURIComponent(uri))).then((b) => new Uint8Array(b));

try {
  const bytes = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(bytes, { uri: path.basename(file), maxIssues: 0, writeTimestamp: false, externalResourceFunction });
  console.log(JSON.stringify(report, null, 2));
  const { numErrors, numWarnings } = report.issues;
  if (numErrors > 0 || numWarnings > 0) {
    console.error(`${file}: ${numErrors} error(s), ${numWarnings} warning(s)`);
    process.exit(1);
  }
} catch (e) {
  console.error(`${file}: ${e}`);
  process.exit(2);
}
