// Runs the Khronos glTF-Validator (pinned in package.json) on one .glb or .gltf file and
// prints its JSON report on stdout; tests/gltf_export.rs parses the report.
// Usage: node tests/gltf/validate.mjs FILE
import fs from "node:fs/promises";
import path from "node:path";
import validator from "gltf-validator";

const file = process.argv[2];
if (!file) {
  console.error("usage: node validate.mjs FILE.glb|FILE.gltf");
  process.exit(2);
}
const bytes = new Uint8Array(await fs.readFile(file));
const report = await validator.validateBytes(bytes, {
  uri: path.basename(file),
  // Every issue, so a test can name the first of each kind.
  maxIssues: 0,
  // A .gltf's buffer is the .bin beside it.
  externalResourceFunction: async (uri) =>
    new Uint8Array(await fs.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)))),
});
process.stdout.write(JSON.stringify(report, null, 1) + "\n");
