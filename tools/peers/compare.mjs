// Issue #3, section 5: runs the peer tools and rotclean on every animated rig of testdata/ and
// prints, per rig, what each leaves of the rotation data and how far it moves the rig.
//
// Per rig and tool: rotation keys and rotation-data bytes as rotation_data.mjs counts them
// (meshopt-compressed bufferViews by their compressed byteLength), the ratio of those bytes to
// `gltfpack -af 0`'s (keeps the key times) and to `gltf-transform resample`'s, the max
// object-space error in mm as `rotclean diff ORIGINAL OUTPUT` measures it (two-file mode, 30 mm
// shell, every key of both files plus 4 points between consecutive keys, and a 1 kHz grid when
// diff offers --grid-hz), and the Khronos validator's error count on the output.
//
// Peers: gltfpack (npm, WASM build) and @gltf-transform/cli, from tools/peers/node_modules
// (`npm ci --prefix tools/peers`) or else from PATH; a peer that is not installed is skipped
// with a note. A run that fails shows as "failed" with the first line of its error.
//
// usage: node tools/peers/compare.mjs [--keep DIR] [--json FILE] [RIG.glb|RIG.gltf ...]
//        node tools/peers/compare.mjs --rd [...]: the rate-distortion mode (rate_distortion.mjs)
//   env ROTCLEAN: the rotclean binary (default: build/rotclean under the repo root)
//   --keep DIR: write the outputs there (default: a temp folder, removed at the end)
//   --json FILE: also write every figure as JSON
// Without rigs: every testdata/*/*.glb|gltf that has a rotation channel.
import { existsSync, mkdirSync, mkdtempSync, rmSync, writeFileSync, readFileSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { readGltfJson, rotationData } from './rotation_data.mjs';
import { findTool, firstLine as firstLineIn, nameCounts, namedInput as namedInputIn, repo, rigName, run, testdataRigs } from './peers_common.mjs';

// ---- arguments --------------------------------------------------------------------------------
const argv = process.argv.slice(2);
if (argv.includes('--rd')) {
  // The rate-distortion mode (issue #11, section 3): see rate_distortion.mjs.
  const { main } = await import('./rate_distortion.mjs');
  process.exit(await main(argv.filter((a) => a !== '--rd')));
}
let keepDir = null, jsonOut = null;
const rigArgs = [];
for (let i = 0; i < argv.length; ++i) {
  if (argv[i] === '--keep') keepDir = argv[++i];
  else if (argv[i] === '--json') jsonOut = argv[++i];
  else if (argv[i] === '-h' || argv[i] === '--help') {
    console.log('usage: node tools/peers/compare.mjs [--keep DIR] [--json FILE] [RIG ...]\n' +
      '  env ROTCLEAN = rotclean binary (default build/rotclean); peers: npm ci --prefix tools/peers');
    process.exit(0);
  } else if (argv[i].startsWith('-')) {
    console.error(`unknown option ${argv[i]}`);
    process.exit(2);
  } else rigArgs.push(argv[i]);
}

const work = keepDir ? (mkdirSync(keepDir, { recursive: true }), path.resolve(keepDir)) : mkdtempSync(path.join(os.tmpdir(), 'rotclean-peers-'));

// ---- tools ------------------------------------------------------------------------------------
const firstLine = (text) => firstLineIn(text, work);
const rotclean = path.resolve(repo, process.env.ROTCLEAN || 'build/rotclean');
const gltfpack = findTool('gltfpack');
const gltfTransform = findTool('gltf-transform');
const validatorScript = path.join(repo, 'tools', 'validator', 'validate.mjs');
const haveValidator = existsSync(path.join(repo, 'tools', 'validator', 'node_modules', 'gltf-validator'));

function versionOf(tool, args) {
  if (!tool) return null;
  const r = run(tool, args);
  return firstLine(r.stdout + r.stderr);
}
const versions = {
  rotclean: existsSync(rotclean) ? versionOf(rotclean, ['--version']) : null,
  gltfpack: gltfpack ? versionOf(gltfpack, ['-v']) : null,
  'gltf-transform': gltfTransform ? versionOf(gltfTransform, ['--version']) : null,
};

// diff's two-file grid is every key of both files plus 4 points between consecutive times; when
// this rotclean's diff offers a uniform grid too (--grid-hz), the error is also sampled at 1 kHz.
const diffHelp = existsSync(rotclean) ? run(rotclean, ['diff', '--help']) : { stdout: '' };
const gridArgs = /--grid-hz\b/.test(diffHelp.stdout) ? ['--grid-hz', '1000'] : [];
const gridText = 'every key of both + 4 points between' + (gridArgs.length ? ', and a 1 kHz grid' : ' (this diff has no --grid-hz: no 1 kHz grid)');

// What each tool row runs: in, out -> [binary, args], or null when the tool is missing.
const VARIANTS = [
  { id: 'gltfpack', label: 'gltfpack', tool: gltfpack, args: (i, o) => ['-i', i, '-o', o] },
  { id: 'gltfpack-af0', label: 'gltfpack -af 0', tool: gltfpack, args: (i, o) => ['-i', i, '-o', o, '-af', '0'] },
  { id: 'gltfpack-cc', label: 'gltfpack -cc', tool: gltfpack, args: (i, o) => ['-i', i, '-o', o, '-cc'] },
  { id: 'gltf-transform', label: 'gltf-transform resample', tool: gltfTransform, args: (i, o) => ['resample', i, o] },
  { id: 'rotclean', label: 'rotclean clean', tool: existsSync(rotclean) ? rotclean : null, args: (i, o) => ['clean', i, '-o', o, '-q', '--report', o + '.report.json'] },
  { id: 'rotclean-meshopt', label: 'rotclean clean --meshopt', tool: existsSync(rotclean) ? rotclean : null, args: (i, o) => ['clean', i, '-o', o, '-q', '--meshopt', '--report', o + '.report.json'] },
];
const MISSING_HINT = {
  gltfpack: 'gltfpack not installed (npm ci --prefix tools/peers)',
  'gltf-transform': 'gltf-transform not installed (npm ci --prefix tools/peers)',
  rotclean: `no rotclean binary at ${rotclean} (set ROTCLEAN)`,
};
const hintFor = (id) => MISSING_HINT[id.startsWith('gltfpack') ? 'gltfpack' : id.startsWith('rotclean') ? 'rotclean' : id];

// ---- node pairing, as rotclean diff pairs the files -------------------------------------------
// diff pairs nodes by name (unique in both files), then the rest by index, and measures B's
// rotation tracks under A's hierarchy. A figure is only right when every rotation-animated node
// of A meets the same node in B: a pairing by index is trusted only when both nodes carry the
// same name (or both none) and B's rotation channels all find a partner.
function pairNodes(a, b) {
  const an = a.nodes ?? [], bn = b.nodes ?? [];
  const ca = nameCounts(an), cb = nameCounts(bn);
  const aToB = new Array(an.length).fill(-1), how = new Array(an.length).fill('');
  const used = new Array(bn.length).fill(false);
  an.forEach((n, i) => {
    if (n.name && ca.get(n.name) === 1 && cb.get(n.name) === 1) {
      const j = bn.findIndex((m) => m.name === n.name);
      aToB[i] = j, used[j] = true, how[i] = 'name';
    }
  });
  for (let i = 0; i < an.length && i < bn.length; ++i)
    if (aToB[i] < 0 && !used[i]) aToB[i] = i, used[i] = true, how[i] = 'index';
  return { aToB, how };
}
function rotationNodes(json) {
  const s = new Set();
  for (const anim of json.animations ?? [])
    for (const ch of anim.channels ?? []) if (ch.target?.path === 'rotation' && ch.target.node !== undefined) s.add(ch.target.node);
  return s;
}
// null when the pairing holds, else why not.
function pairingProblem(a, b, structural) {
  const { aToB, how } = pairNodes(a, b);
  const an = a.nodes ?? [], bn = b.nodes ?? [];
  for (const i of rotationNodes(a)) {
    const j = aToB[i];
    if (j < 0) return `node ${an[i]?.name || '#' + i} has no partner in the output`;
    if (how[i] === 'index' && (an[i].name ?? '') !== (bn[j].name ?? ''))
      return `node ${an[i].name || '#' + i} paired by index with ${bn[j].name || '#' + j}`;
  }
  const bad = structural.find((s) => /only in B \(not compared\)|missing in B \(not compared\)/.test(s) && !/^node /.test(s));
  return bad ? `diff: ${bad}` : null;
}

// ---- one output -------------------------------------------------------------------------------
function measure(orig, origJson, out) {
  const r = { rotation: null, diff_mm: null, diff_note: null, pairing: null, structural: [], validator: null };
  let json;
  try {
    json = readGltfJson(out);
    r.rotation = rotationData(json);
  } catch (e) {
    r.diff_note = `unreadable: ${e.message}`;
    return r;
  }
  if (existsSync(rotclean)) {
    const jf = out + '.diff.json';
    const d = run(rotclean, ['diff', orig, out, '--json', jf, '-q', ...gridArgs]);
    if (!d.ok || !existsSync(jf)) r.diff_note = `diff failed: ${firstLine(d.stderr + d.stdout)}`;
    else {
      const dj = JSON.parse(readFileSync(jf, 'utf8'));
      r.structural = dj.structural ?? [];
      r.pairing = pairingProblem(origJson, json, r.structural);
      if (r.pairing) r.diff_note = `pairing failed: ${r.pairing}`;
      else r.diff_mm = dj.overall?.max_object_mm ?? null;
      r.diff_deg = dj.overall?.max_angle_deg ?? null;
    }
  }
  if (haveValidator) {
    const v = run('node', [validatorScript, out]);
    try {
      const line = JSON.parse(v.stdout.trim().split('\n').pop());
      r.validator = { errors: line.errors, warnings: line.warnings, codes: line.codes, messages: line.messages };
    } catch {
      r.validator = { errors: null, note: firstLine(v.stderr + v.stdout) };
    }
  }
  return r;
}

// rotclean's own account of a clean (its report's totals), to cross-check the count and diff.
function cleanReport(file) {
  if (!existsSync(file)) return null;
  try {
    const t = JSON.parse(readFileSync(file, 'utf8')).totals ?? {};
    return { rotation_bytes_out: t.rotation_bytes_out, max_object_mm: t.max_object_mm };
  } catch {
    return null;
  }
}

// ---- rigs -------------------------------------------------------------------------------------
const rigs = rigArgs.length ? rigArgs.map((r) => path.resolve(r)) : testdataRigs();
const results = [];
const skipped = [];
const usedNames = new Set();

for (const rig of rigs) {
  let origJson;
  try {
    origJson = readGltfJson(rig);
  } catch (e) {
    skipped.push(`${path.relative(repo, rig)}: unreadable (${e.message})`);
    continue;
  }
  const orig = rotationData(origJson);
  // The rig's name: its file's, or its folder's when that differs (testdata/Fox-meshopt/Fox.glb),
  // made unique so that outputs never collide.
  const name = rigName(rig, usedNames);
  if (orig.animations === 0) { skipped.push(`${name}: no animation`); continue; }
  if (orig.rotation_channels === 0) { skipped.push(`${name}: no rotation channel`); continue; }
  const named = namedInputIn(rig, origJson, name, work);
  const input = named.input, inputJson = named.json ?? origJson;
  const rigResult = { rig: path.relative(repo, rig), name, original: orig, renamed_nodes: named.renamed, rows: [] };
  for (const v of VARIANTS) {
    const row = { id: v.id, label: v.label };
    if (!v.tool) {
      row.status = 'skipped';
      row.note = hintFor(v.id);
      rigResult.rows.push(row);
      continue;
    }
    const out = path.join(work, `${name}.${v.id}.glb`);
    rmSync(out, { force: true });
    const t0 = Date.now();
    const r = run(v.tool, v.args(input, out));
    row.seconds = (Date.now() - t0) / 1000;
    if (!r.ok || !existsSync(out)) {
      row.status = 'failed';
      row.note = firstLine(r.stderr + r.stdout);
    } else {
      row.status = 'ok';
      row.output = out;
      Object.assign(row, measure(input, inputJson, out));
      row.report = cleanReport(out + '.report.json');
    }
    rigResult.rows.push(row);
  }
  results.push(rigResult);
  printRig(rigResult);
}
printSummary();
if (jsonOut) writeFileSync(jsonOut, JSON.stringify({ versions, rotclean, results, skipped }, null, 1) + '\n');
if (!keepDir) rmSync(work, { recursive: true, force: true });

// ---- printing ---------------------------------------------------------------------------------
function pad(s, n, right = false) {
  s = String(s);
  return right ? s.padStart(n) : s.padEnd(n);
}
function ratio(bytes, ref) {
  if (bytes == null || !ref) return '-';
  return (bytes / ref).toFixed(2) + 'x';
}
function mm(x) {
  if (x == null) return '-';
  return x >= 100 ? x.toFixed(0) : x >= 1 ? x.toFixed(2) : x.toFixed(4);
}
// The error column: a figure, or why there is none.
function mmText(r) {
  if (r.diff_mm != null) return mm(r.diff_mm);
  if (r.diff_note?.startsWith('pairing')) return 'unpaired';
  return r.diff_note?.startsWith('diff failed') ? 'no diff' : 'n/a';
}
function deg(r) {
  return r.diff_mm != null && r.diff_deg != null ? r.diff_deg.toFixed(2) : '-';
}
function rowBytes(rig, id) {
  const r = rig.rows.find((x) => x.id === id);
  return r?.status === 'ok' ? r.rotation?.rotation_bytes : null;
}

function printRig(rig) {
  const af0 = rowBytes(rig, 'gltfpack-af0'), gt = rowBytes(rig, 'gltf-transform');
  const o = rig.original;
  console.log(`\n== ${rig.rig}: ${o.animations} animation(s), ${o.rotation_channels} rotation channel(s)` +
    (o.cubicspline_channels ? `, ${o.cubicspline_channels} CUBICSPLINE` : '') +
    (rig.renamed_nodes ? ` (tools run on a copy that names ${rig.renamed_nodes} unnamed node(s), for diff's pairing)` : ''));
  const head = pad('tool', 26) + pad('keys', 7, true) + pad('rot bytes', 11, true) + pad('compr', 7, true) +
    pad('/af0', 7, true) + pad('/gt', 7, true) + pad('max mm', 10, true) + pad('max deg', 9, true) +
    pad('val.err', 9, true) + '  note';
  console.log(head);
  console.log('-'.repeat(head.length + 10));
  console.log(pad('original', 26) + pad(o.rotation_keys, 7, true) + pad(o.rotation_bytes, 11, true) +
    pad(o.compressed, 7, true) + pad(ratio(o.rotation_bytes, af0), 7, true) + pad(ratio(o.rotation_bytes, gt), 7, true) +
    pad('0', 10, true) + pad('0', 9, true));
  for (const r of rig.rows) {
    if (r.status !== 'ok') {
      console.log(pad(r.label, 26) + pad(r.status, 7, true) + '  ' + r.note);
      continue;
    }
    const rot = r.rotation;
    const notes = [];
    if (r.diff_note) notes.push(r.diff_note);
    if (rot?.shared_compressed_views) notes.push(`${rot.shared_compressed_views} compressed view(s) shared with other data`);
    const missing = r.structural.filter((s) => /missing in B \(compared with B's rest/.test(s)).length;
    if (missing) notes.push(`${missing} track(s) dropped (compared with rest)`);
    const ranges = r.structural.filter((s) => /: time range /.test(s)).length;
    if (ranges) notes.push(`time range changed in ${ranges} animation(s)`);
    if (r.validator?.errors) notes.push(Object.keys(r.validator.codes ?? {}).join(','));
    const rep = r.report;
    if (rep && rep.rotation_bytes_out != null && rep.rotation_bytes_out !== rot?.rotation_bytes)
      notes.push(`its report says ${rep.rotation_bytes_out} bytes`);
    if (rep && rep.max_object_mm != null && r.diff_mm != null && Math.abs(rep.max_object_mm - r.diff_mm) > 1e-4)
      notes.push(`its report says ${mm(rep.max_object_mm)} mm`);
    console.log(pad(r.label, 26) + pad(rot?.rotation_keys ?? '-', 7, true) + pad(rot?.rotation_bytes ?? '-', 11, true) +
      pad(rot?.compressed ?? '-', 7, true) + pad(ratio(rot?.rotation_bytes, af0), 7, true) +
      pad(ratio(rot?.rotation_bytes, gt), 7, true) + pad(mmText(r), 10, true) + pad(deg(r), 9, true) +
      pad(r.validator ? (r.validator.errors ?? '?') : 'n/a', 9, true) + (notes.length ? '  ' + notes.join('; ') : ''));
  }
}

function printSummary() {
  console.log('\n== summary: rotclean clean (defaults) against the peers; target: max mm <= 0.1, bytes <= 0.5x of ' +
    'gltfpack -af 0 and of gltf-transform, --meshopt <= 0.5x of gltfpack -cc');
  const head = pad('rig', 22) + pad('rotclean mm', 12, true) + pad('/af0', 7, true) + pad('/gt', 7, true) +
    pad('meshopt mm', 12, true) + pad('/cc', 7, true) + pad('gltfpack mm', 12, true) + pad('af0 mm', 10, true) +
    pad('cc mm', 10, true) + pad('gt mm', 10, true) + '  targets';
  console.log(head);
  console.log('-'.repeat(head.length + 6));
  let met = 0, total = 0;
  for (const rig of results) {
    const get = (id) => rig.rows.find((x) => x.id === id);
    const rc = get('rotclean'), rm = get('rotclean-meshopt');
    const af0 = rowBytes(rig, 'gltfpack-af0'), gt = rowBytes(rig, 'gltf-transform'), cc = rowBytes(rig, 'gltfpack-cc');
    const mmOf = (r) => (r?.status !== 'ok' ? (r?.status ?? '-') : mmText(r));
    const fails = [];
    const check = (cond, what) => { if (cond === false) fails.push(what); };
    if (rc?.status !== 'ok') fails.push('clean ' + (rc?.status ?? 'missing'));
    else {
      check(rc.diff_mm != null && rc.diff_mm <= 0.1, 'mm');
      if (af0) check(rc.rotation.rotation_bytes <= 0.5 * af0, '/af0');
      if (gt) check(rc.rotation.rotation_bytes <= 0.5 * gt, '/gt');
      if (rc.validator?.errors) fails.push('validator');
    }
    if (rm?.status !== 'ok') fails.push('--meshopt ' + (rm?.status ?? 'missing'));
    else {
      check(rm.diff_mm != null && rm.diff_mm <= 0.1, 'meshopt mm');
      if (cc) check(rm.rotation.rotation_bytes <= 0.5 * cc, '/cc');
      if (rm.validator?.errors) fails.push('meshopt validator');
    }
    total += 1;
    if (!fails.length) met += 1;
    console.log(pad(rig.name, 22) + pad(mmOf(rc), 12, true) + pad(ratio(rowBytes(rig, 'rotclean'), af0), 7, true) +
      pad(ratio(rowBytes(rig, 'rotclean'), gt), 7, true) + pad(mmOf(rm), 12, true) +
      pad(ratio(rowBytes(rig, 'rotclean-meshopt'), cc), 7, true) + pad(mmOf(get('gltfpack')), 12, true) +
      pad(mmOf(get('gltfpack-af0')), 10, true) + pad(mmOf(get('gltfpack-cc')), 10, true) +
      pad(mmOf(get('gltf-transform')), 10, true) + '  ' + (fails.length ? 'MISSED: ' + fails.join(', ') : 'met'));
  }
  console.log(`targets met on ${met} of ${total} rig(s)`);
  if (skipped.length) console.log('skipped: ' + skipped.join('; '));
  const commit = run('git', ['-C', repo, 'log', '-1', '--format=%h %cd', '--date=format:%H:%M']);
  if (commit.ok) console.log(`tree: main at ${commit.stdout.trim()} (rotclean binary ${path.relative(repo, rotclean) || rotclean})`);
  console.log('versions: ' + Object.entries(versions).map(([k, v]) => `${k} ${v ?? 'not installed'}`).join(', '));
  console.log(`max mm: rotclean diff ORIGINAL OUTPUT${gridArgs.map((a) => ' ' + a).join('')} (two files, 30 mm shell, grid: ${gridText}); ` +
    '/af0, /gt, /cc: rotation-data bytes over gltfpack -af 0\'s, gltf-transform resample\'s, gltfpack -cc\'s');
}
