// What the peer scripts (compare.mjs, rate_distortion.mjs) share: running a tool, finding the
// peers, naming rigs, the default rig list, and the copy with unique node names that every tool
// runs on (so that nodes pair by name between a rig and any tool's output).
import { spawnSync } from 'node:child_process';
import { copyFileSync, existsSync, mkdirSync, readdirSync, readFileSync, statSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

export const here = path.dirname(fileURLToPath(import.meta.url));
export const repo = path.resolve(here, '..', '..');
const TIMEOUT_MS = 15 * 60 * 1000;

export function run(cmd, args, opts = {}) {
  const r = spawnSync(cmd, args, { encoding: 'utf8', timeout: TIMEOUT_MS, maxBuffer: 64 << 20, ...opts });
  const err = r.error ? r.error.message : '';
  return { ok: !r.error && r.status === 0, status: r.status, stdout: r.stdout ?? '', stderr: (r.stderr ?? '') + err };
}

// The first line that says something (skips blank lines and bare usage banners); paths under
// `work` (the temp folder) keep only their file names.
export function firstLine(text, work = null) {
  if (work) text = text.split(work + path.sep).join('');
  const lines = text.split('\n').map((l) => l.trim()).filter(Boolean);
  return lines.find((l) => /error|fail|unknown|invalid|cannot|not /i.test(l)) ?? lines[0] ?? '(no message)';
}

// tools/peers/node_modules/.bin/NAME (npm ci --prefix tools/peers), else NAME on PATH, else null.
export function findTool(name) {
  const local = path.join(here, 'node_modules', '.bin', name);
  if (existsSync(local)) return local;
  const which = run('sh', ['-c', `command -v ${name}`]);
  return which.ok ? which.stdout.trim() : null;
}

export function nameCounts(nodes) {
  const c = new Map();
  for (const n of nodes) if (n.name) c.set(n.name, (c.get(n.name) ?? 0) + 1);
  return c;
}

// Gives every node without a unique name one ("NAME_i" / "node_i"); returns how many it named.
export function uniqueNames(json) {
  const counts = nameCounts(json.nodes ?? []);
  const taken = new Set(counts.keys());
  let changed = 0;
  (json.nodes ?? []).forEach((n, i) => {
    if (n.name && counts.get(n.name) === 1) return;
    let name = `${n.name || 'node'}_${i}`;
    while (taken.has(name)) name += '_';
    taken.add(name);
    n.name = name;
    changed += 1;
  });
  return changed;
}

function writeGlbWithJson(src, dst, json) {
  const bytes = readFileSync(src);
  const oldLength = bytes.readUInt32LE(12);
  let text = Buffer.from(JSON.stringify(json), 'utf8');
  const padded = Buffer.alloc((text.length + 3) & ~3, 0x20);
  text.copy(padded);
  const rest = bytes.subarray(20 + oldLength);  // the BIN chunk (header included), if any
  const header = Buffer.alloc(20);
  header.writeUInt32LE(0x46546c67, 0);
  header.writeUInt32LE(2, 4);
  header.writeUInt32LE(20 + padded.length + rest.length, 8);
  header.writeUInt32LE(padded.length, 12);
  header.writeUInt32LE(0x4e4f534a, 16);
  writeFileSync(dst, Buffer.concat([header, padded, rest]));
}

// The file the tools run on: the rig itself, or (when some node lacks a unique name) a copy in
// `work` whose nodes all carry one (.gltf: beside copies of the files of its folder, so relative
// URIs still resolve). Returns { input, json (the copy's, when made), renamed }.
export function namedInput(rig, json, name, work) {
  const copy = structuredClone(json);
  const renamed = uniqueNames(copy);
  if (renamed === 0) return { input: rig, renamed };
  const dir = path.join(work, `${name}.named`);
  mkdirSync(dir, { recursive: true });
  const dst = path.join(dir, path.basename(rig));
  if (/\.glb$/i.test(rig)) writeGlbWithJson(rig, dst, copy);
  else {
    for (const f of readdirSync(path.dirname(rig))) {
      const from = path.join(path.dirname(rig), f);
      if (f !== path.basename(rig) && statSync(from).isFile()) copyFileSync(from, path.join(dir, f));
    }
    writeFileSync(dst, JSON.stringify(copy));
  }
  return { input: dst, json: copy, renamed };
}

// Every testdata/*/*.glb|gltf, sorted.
export function testdataRigs() {
  const root = path.join(repo, 'testdata');
  const rigs = [];
  for (const d of readdirSync(root).sort()) {
    const dir = path.join(root, d);
    if (!statSync(dir).isDirectory()) continue;
    for (const f of readdirSync(dir).sort()) if (/\.(glb|gltf)$/i.test(f)) rigs.push(path.join(dir, f));
  }
  return rigs;
}

// A rig's short name: its file's, or its folder's when that extends it (testdata/Fox-meshopt/
// Fox.glb -> Fox-meshopt), made unique against `used` so that outputs never collide.
export function rigName(rig, used) {
  const base = path.basename(rig).replace(/\.(glb|gltf)$/i, '');
  const folder = path.basename(path.dirname(rig));
  let name = folder.startsWith(base) && folder !== base ? folder : base;
  while (used.has(name)) name += '_';
  used.add(name);
  return name;
}
