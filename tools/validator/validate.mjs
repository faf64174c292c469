// Runs the Khronos glTF validator on each file given and prints one JSON line per file:
// {"file", "errors", "warnings", "infos", "hints", "codes": {CODE: count}, "messages": [...]}.
// Exit status: 0 when no file has an error, 1 when any has, 2 on usage or I/O problems.
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import validator from 'gltf-validator';

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: node validate.mjs FILE.gltf|FILE.glb ...');
  process.exit(2);
}
let anyErrors = false;
for (const file of files) {
  let bytes;
  try {
    bytes = new Uint8Array(await readFile(file));
  } catch (e) {
    console.error(`${file}: ${e.message}`);
    process.exit(2);
  }
  const dir = path.dirname(file);
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 1000,
    externalResourceFunction: (uri) =>
      readFile(path.resolve(dir, decodeURIComponent(uri))).then((b) => new Uint8Array(b)),
  });
  const issues = report.issues;
  const codes = {};
  const messages = [];
  for (const m of issues.messages) {
    if (m.severity === 0) {
      codes[m.code] = (codes[m.code] || 0) + 1;
      if (messages.length < 20) messages.push(`${m.code} ${m.pointer || ''}: ${m.message}`);
    }
  }
  if (issues.numErrors > 0) anyErrors = true;
  console.log(JSON.stringify({ file, errors: issues.numErrors, warnings: issues.numWarnings,
    infos: issues.numInfos, hints: issues.numHints, codes, messages }));
}
process.exit(anyErrors ? 1 : 0);
