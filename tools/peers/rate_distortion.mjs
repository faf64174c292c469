// Issue #11, section 3: rotclean against the peers at equal error, as three.js plays the files.
//
// For each rig and each peer setting (gltfpack defaults, gltfpack -af 0, gltf-transform resample,
// gltfpack -cc): the peer's error is measured by the three.js judge (tools/threejs/compare.mjs
// ORIGINAL OUTPUT --rate 1000 --normalize-original --pair-by-name: virtual vertices at 30 mm from
// every joint, a 1 kHz grid plus every key, nodes paired by name because gltfpack adds, drops and
// reorders nodes); rotclean then cleans the same input with --max-error-mm set to that error
// (--meshopt against -cc), and its output is judged the same way. Printed per pair: both tools'
// rotation bytes (rotation_data.mjs: meshopt views charged as compressed), both judged errors,
// rotclean's bytes over the peer's, and a verdict: LARGER (rotclean stores more) and / or OVER
// (rotclean errs more than the peer in three.js). A peer error below 1e-4 mm is floored to
// 1e-3 mm for the budget (rotclean's budget must be positive; the row says so).
//
// With --svg-dir DIR, one SVG per rig: rotclean's bytes against its budget over a sweep (rotclean
// sweep --json, or a loop over clean when the binary has no sweep), each peer's point, and the
// rotclean point paired with it (at its three.js error).
//
// usage: node tools/peers/rate_distortion.mjs [--keep DIR] [--json FILE] [--svg-dir DIR] [RIG ...]
//   (also: node tools/peers/compare.mjs --rd ...)
// Without rigs: every testdata rig, ../shared/rigs/BrainStem/BrainStem.glb,
// ../shared/mocap/pirouette.glb, and a rotclean_gen clip when the tree has tools/gen and the
// binary is built (beside ROTCLEAN, or env ROTCLEAN_GEN). env ROTCLEAN: the rotclean binary.
import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { readGltfJson, rotationData } from './rotation_data.mjs';
import { findTool, firstLine, namedInput, repo, rigName, run, testdataRigs } from './peers_common.mjs';
import { rdSvg } from './rd_svg.mjs';

const FLOOR_BELOW_MM = 1e-4, FLOOR_MM = 1e-3;
const SWEEP_ERRORS = [0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5];
const judgeScript = path.join(repo, 'tools', 'threejs', 'compare.mjs');

function parseArgs(argv) {
  const o = { keep: null, json: null, svgDir: null, rigs: [] };
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    if (a === '--keep' || a === '--json' || a === '--svg-dir') {
      if (i + 1 >= argv.length) throw new Error(`${a} needs a value`);
      o[{ '--keep': 'keep', '--json': 'json', '--svg-dir': 'svgDir' }[a]] = argv[++i];
    } else if (a === '-h' || a === '--help') o.help = true;
    else if (a.startsWith('-')) throw new Error(`unknown option ${a}`);
    else o.rigs.push(path.resolve(a));
  }
  return o;
}

// The three.js judge's figures for OUT against ORIG: { mm, unpaired[] } or { error }.
function judge(orig, out) {
  const r = run('node', [judgeScript, orig, out, '--rate', '1000', '--normalize-original', '--pair-by-name']);
  try {
    const j = JSON.parse(r.stdout.trim().split('\n').pop());
    return { mm: j.max_object_mm, deg: j.max_angle_deg, unpaired: j.unpaired ?? [] };
  } catch {
    return { error: `judge failed: ${firstLine(r.stderr + r.stdout)}` };
  }
}

function rotationNodeNames(json) {
  const names = new Set();
  for (const anim of json.animations ?? [])
    for (const ch of anim.channels ?? [])
      if (ch.target?.path === 'rotation' && ch.target.node !== undefined) names.add(json.nodes?.[ch.target.node]?.name);
  return names;
}

function bytesOf(file) {
  return rotationData(readGltfJson(file)).rotation_bytes;
}

// The default rigs: testdata, BrainStem, the mocap clip and a generated clip (when available).
function defaultRigs(ctx) {
  const rigs = testdataRigs();
  for (const f of ['rigs/BrainStem/BrainStem.glb', 'mocap/pirouette.glb']) {
    const p = path.resolve(repo, '..', 'shared', f);
    if (existsSync(p)) rigs.push(p);
    else ctx.skipped.push(`${path.relative(repo, p)}: not found`);
  }
  const gen = process.env.ROTCLEAN_GEN ? path.resolve(process.env.ROTCLEAN_GEN) : path.join(path.dirname(ctx.rotclean), 'rotclean_gen');
  if (!existsSync(path.join(repo, 'tools', 'gen'))) ctx.notes.push('no tools/gen in this tree: no rotclean_gen clip');
  else if (!existsSync(gen)) ctx.notes.push(`tools/gen is here but ${path.relative(repo, gen)} is not built: no generated clip`);
  else {
    const out = path.join(ctx.work, 'rotclean_gen.glb');
    const r = run(gen, ['-o', out]);
    if (r.ok && existsSync(out)) rigs.push(out);
    else ctx.skipped.push(`rotclean_gen: ${firstLine(r.stderr + r.stdout)}`);
  }
  return rigs;
}

// One peer setting on one rig, then rotclean at the peer's judged error.
function pair(ctx, rig, peer) {
  const row = { peer: peer.id, label: peer.label };
  const out = path.join(ctx.work, `${rig.name}.${peer.id}.glb`);
  rmSync(out, { force: true });
  const p = run(peer.tool, peer.args(rig.input, out));
  if (!p.ok || !existsSync(out)) return { ...row, status: 'failed', note: firstLine(p.stderr + p.stdout, ctx.work) };
  row.peer_bytes = bytesOf(out);
  const pj = judge(rig.input, out);
  if (pj.error) return { ...row, status: 'failed', note: pj.error };
  row.peer_mm = pj.mm;
  row.dropped = pj.unpaired.filter((n) => rig.rotationNodes.has(n));
  row.floored = pj.mm < FLOOR_BELOW_MM;
  row.budget_mm = row.floored ? FLOOR_MM : pj.mm;

  const rc = path.join(ctx.work, `${rig.name}.rotclean-vs-${peer.id}.glb`);
  const budget = String(row.budget_mm);
  const args = ['clean', rig.input, '-o', rc, '-q', '--max-error-mm', budget, '--report', rc + '.json'];
  if (peer.meshopt) args.push('--meshopt');
  const c = run(ctx.rotclean, args);
  if (!c.ok) return { ...row, status: 'failed', note: `rotclean: ${firstLine(c.stderr + c.stdout, ctx.work)}` };
  row.rotclean_bytes = bytesOf(rc);
  row.report_mm = JSON.parse(readFileSync(rc + '.json', 'utf8')).totals?.max_object_mm ?? null;
  const rj = judge(rig.input, rc);
  if (rj.error) return { ...row, status: 'failed', note: rj.error };
  row.rotclean_mm = rj.mm;
  if (peer.meshopt) {
    // The same budget without --meshopt: tiny streams can come out larger compressed.
    const plain = path.join(ctx.work, `${rig.name}.rotclean-plain-vs-${peer.id}.glb`);
    if (run(ctx.rotclean, ['clean', rig.input, '-o', plain, '-q', '--max-error-mm', budget]).ok)
      row.plain_bytes = bytesOf(plain);
  }
  row.ratio = row.peer_bytes > 0 ? row.rotclean_bytes / row.peer_bytes : null;
  row.verdict = [];
  if (row.rotclean_bytes > row.peer_bytes) row.verdict.push('LARGER');
  if (row.rotclean_mm > row.budget_mm) row.verdict.push('OVER');
  if (row.plain_bytes != null && row.rotclean_bytes > row.plain_bytes) row.verdict.push('MESHOPT>PLAIN');
  if (row.verdict.includes('LARGER') && peer.drops_rest) {
    // gltfpack deletes tracks that stay at the node's rest rotation; rotclean keeps them unless
    // asked (--drop-rest), because a player that mixes animations shows the difference. The
    // like-for-like figure, judged the same way (the verdict stays the default's).
    const dr = path.join(ctx.work, `${rig.name}.rotclean-drop-rest-vs-${peer.id}.glb`);
    const d = run(ctx.rotclean, [...args.filter((a) => a !== '--report' && a !== rc + '.json').map((a) => (a === rc ? dr : a)), '--drop-rest']);
    const dj = d.ok ? judge(rig.input, dr) : { error: 'failed' };
    if (!dj.error) row.drop_rest = { bytes: bytesOf(dr), mm: dj.mm };
  }
  row.status = 'ok';
  return row;
}

// rotclean's curve on a rig: [{ budget_mm, bytes, measured_mm }] from `rotclean sweep --json`
// (bytes as its report counts them), else from one clean --report per budget.
function curve(ctx, rig, budgets) {
  const errors = [...new Set([...SWEEP_ERRORS, ...budgets])].sort((a, b) => a - b);
  const list = errors.map(String).join(',');
  if (ctx.hasSweep) {
    const jf = path.join(ctx.work, `${rig.name}.sweep.json`);
    const r = run(ctx.rotclean, ['sweep', rig.input, '--errors', list, '--json', jf, '-q']);
    if (!r.ok) return { error: firstLine(r.stderr + r.stdout, ctx.work) };
    return { points: JSON.parse(readFileSync(jf, 'utf8')).points.map((p) => ({ budget_mm: p.max_error_mm, bytes: p.rotation_bytes_out, measured_mm: p.max_object_mm })) };
  }
  const points = [];
  for (const e of errors) {
    const out = path.join(ctx.work, `${rig.name}.curve.glb`);
    const r = run(ctx.rotclean, ['clean', rig.input, '-o', out, '-q', '--max-error-mm', String(e), '--report', out + '.json']);
    if (!r.ok) return { error: firstLine(r.stderr + r.stdout, ctx.work) };
    const t = JSON.parse(readFileSync(out + '.json', 'utf8')).totals;
    points.push({ budget_mm: e, bytes: t.rotation_bytes_out, measured_mm: t.max_object_mm });
  }
  return { points };
}

function loadRig(ctx, file) {
  let json;
  try {
    json = readGltfJson(file);
  } catch (e) {
    ctx.skipped.push(`${path.relative(repo, file)}: unreadable (${e.message})`);
    return null;
  }
  const name = rigName(file, ctx.usedNames);
  const orig = rotationData(json);
  if (orig.rotation_channels === 0) {
    ctx.skipped.push(`${name}: ${orig.animations ? 'no rotation channel' : 'no animation'}`);
    return null;
  }
  const named = namedInput(file, json, name, ctx.work);
  return { file, name, input: named.input, renamed: named.renamed, orig, rotationNodes: rotationNodeNames(named.json ?? json) };
}

export async function main(argv) {
  let o;
  try {
    o = parseArgs(argv);
  } catch (e) {
    console.error(`${e.message}\nusage: node tools/peers/rate_distortion.mjs [--keep DIR] [--json FILE] [--svg-dir DIR] [RIG ...]`);
    return 2;
  }
  if (o.help) {
    console.log('usage: node tools/peers/rate_distortion.mjs [--keep DIR] [--json FILE] [--svg-dir DIR] [RIG ...]\n' +
      '  env ROTCLEAN = rotclean binary (default build/rotclean); peers: npm ci --prefix tools/peers; judge: npm ci --prefix tools/threejs');
    return 0;
  }
  const rotclean = path.resolve(repo, process.env.ROTCLEAN || 'build/rotclean');
  if (!existsSync(rotclean)) { console.error(`no rotclean binary at ${rotclean} (set ROTCLEAN)`); return 2; }
  if (!existsSync(path.join(repo, 'tools', 'threejs', 'node_modules', 'three'))) { console.error('the three.js judge is not installed: npm ci --prefix tools/threejs'); return 2; }
  const work = o.keep ? (mkdirSync(o.keep, { recursive: true }), path.resolve(o.keep)) : mkdtempSync(path.join(os.tmpdir(), 'rotclean-rd-'));
  if (o.svgDir) mkdirSync(o.svgDir, { recursive: true });
  const ctx = { rotclean, work, skipped: [], notes: [], usedNames: new Set(), hasSweep: run(rotclean, ['sweep', '--help']).ok };
  const gltfpack = findTool('gltfpack'), gltfTransform = findTool('gltf-transform');
  const peers = [
    { id: 'gltfpack', label: 'gltfpack', tool: gltfpack, args: (i, out) => ['-i', i, '-o', out], drops_rest: true, target: 0.5 },
    { id: 'gltfpack-af0', label: 'gltfpack -af 0', tool: gltfpack, args: (i, out) => ['-i', i, '-o', out, '-af', '0'], drops_rest: true, target: 0.8 },
    { id: 'gltf-transform', label: 'gltf-transform resample', tool: gltfTransform, args: (i, out) => ['resample', i, out], target: 0.5 },
    { id: 'gltfpack-cc', label: 'gltfpack -cc', tool: gltfpack, args: (i, out) => ['-i', i, '-o', out, '-cc'], meshopt: true, drops_rest: true, target: 0.8 },
  ];
  for (const p of peers) if (!p.tool) ctx.notes.push(`${p.label}: not installed (npm ci --prefix tools/peers), skipped`);
  const results = [];
  printHead();
  for (const file of o.rigs.length ? o.rigs : defaultRigs(ctx)) {
    const rig = loadRig(ctx, file);
    if (!rig) continue;
    const rows = peers.filter((p) => p.tool).map((p) => pair(ctx, rig, p));
    const result = { rig: path.relative(repo, file), name: rig.name, renamed_nodes: rig.renamed, rows };
    rows.forEach((r) => printRow(rig.name, r));
    if (o.svgDir) {
      const c = curve(ctx, rig, rows.filter((r) => r.status === 'ok').map((r) => r.budget_mm));
      result.curve = c.points ?? null;
      if (c.error) ctx.notes.push(`${rig.name}: no curve (${c.error})`);
      else writeFileSync(path.join(o.svgDir, `${rig.name}.svg`), rdSvg({ title: `${rig.name}: rotclean against the peers at equal error`, curve: c.points, rows, sweep: ctx.hasSweep }));
    }
    results.push(result);
  }
  printSummary(results, peers, ctx);
  if (o.json) writeFileSync(o.json, JSON.stringify({ rotclean, results, skipped: ctx.skipped, notes: ctx.notes }, null, 1) + '\n');
  if (!o.keep) rmSync(work, { recursive: true, force: true });
  return 0;
}

// ---- printing ---------------------------------------------------------------------------------
const pad = (s, n, right = true) => (right ? String(s).padStart(n) : String(s).padEnd(n));
const mm = (x) => (x == null ? '-' : x >= 100 ? x.toFixed(0) : x >= 1 ? x.toFixed(2) : x >= 0.001 ? x.toFixed(4) : x.toExponential(1));
const ratioText = (r) => (r == null ? '-' : r.toFixed(2) + 'x');

function printHead() {
  const h = pad('rig', 20, false) + pad('peer', 24, false) + pad('peer B', 9) + pad('peer mm', 10) + pad('budget', 10) +
    pad('rotclean B', 11) + pad('rc mm', 9) + pad('report', 9) + pad('ratio', 8) + '  verdict';
  console.log(h + '\n' + '-'.repeat(h.length + 12));
}

function printRow(name, r) {
  if (r.status !== 'ok') {
    console.log(pad(name, 20, false) + pad(r.label, 24, false) + `  ${r.status}: ${r.note}`);
    return;
  }
  const notes = [];
  if (r.floored) notes.push(`peer error ${mm(r.peer_mm)} mm floored to ${FLOOR_MM} mm`);
  if (r.dropped.length) notes.push(`${r.dropped.length} animated node(s) the peer dropped (not judged)`);
  if (r.plain_bytes != null) notes.push(`plain ${r.plain_bytes} B`);
  if (r.drop_rest) notes.push(`--drop-rest, as the peer drops rest tracks: ${r.drop_rest.bytes} B, ${mm(r.drop_rest.mm)} mm, ${ratioText(r.drop_rest.bytes / r.peer_bytes)}`);
  console.log(pad(name, 20, false) + pad(r.label, 24, false) + pad(r.peer_bytes, 9) + pad(mm(r.peer_mm), 10) +
    pad(mm(r.budget_mm), 10) + pad(r.rotclean_bytes, 11) + pad(mm(r.rotclean_mm), 9) + pad(mm(r.report_mm), 9) +
    pad(ratioText(r.ratio), 8) + '  ' + (r.verdict.join(' ') || 'ok') + (notes.length ? `  (${notes.join('; ')})` : ''));
}

function median(xs) {
  const s = [...xs].sort((a, b) => a - b);
  if (!s.length) return null;
  return s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2;
}

function printSummary(results, peers, ctx) {
  const ok = results.flatMap((r) => r.rows.filter((x) => x.status === 'ok'));
  const larger = ok.filter((x) => x.verdict.includes('LARGER')).length;
  const over = ok.filter((x) => x.verdict.includes('OVER')).length;
  const either = ok.filter((x) => x.verdict.includes('LARGER') || x.verdict.includes('OVER')).length;
  console.log(`\n== summary over ${results.length} rig(s), ${ok.length} pair(s)` +
    ` (${results.flatMap((r) => r.rows).length - ok.length} failed): rotclean LARGER on ${larger}, OVER on ${over}, either on ${either}`);
  const dr = ok.filter((x) => x.drop_rest);
  if (dr.length)
    console.log(`of the LARGER pairs against gltfpack, ${dr.filter((x) => x.drop_rest.bytes <= x.peer_bytes && x.drop_rest.mm <= x.budget_mm).length} of ${dr.length}` +
      ' are neither larger nor over with --drop-rest (gltfpack deletes tracks at the rest rotation; rotclean keeps them by default)');
  const mo = ok.filter((x) => x.verdict.includes('MESHOPT>PLAIN')).length;
  console.log(`rotclean --meshopt larger than plain at the same budget on ${mo} of ${ok.filter((x) => x.plain_bytes != null).length} -cc pair(s)`);
  for (const p of peers) {
    const rows = ok.filter((x) => x.peer === p.id && x.ratio != null);
    const m = median(rows.map((x) => x.ratio));
    const worst = rows.length ? Math.max(...rows.map((x) => x.ratio)) : null;
    console.log(pad(p.label, 24, false) + ` median ${ratioText(m)} over ${rows.length} rig(s), worst ${ratioText(worst)};` +
      ` target <= ${p.target}x: ${m == null ? 'n/a' : m <= p.target ? 'met' : 'MISSED'}`);
  }
  const floored = ok.filter((x) => x.floored).length;
  if (floored) console.log(`${floored} pair(s) had a peer error below ${FLOOR_BELOW_MM} mm: rotclean's budget was floored to ${FLOOR_MM} mm, OVER judged against the floor`);
  if (ctx.skipped.length) console.log('skipped: ' + ctx.skipped.join('; '));
  for (const n of ctx.notes) console.log('note: ' + n);
  const commit = run('git', ['-C', repo, 'log', '-1', '--format=%h %cd', '--date=format:%H:%M']);
  console.log(`tree: ${commit.ok ? commit.stdout.trim() : '?'}; rotclean ${firstLine(run(ctx.rotclean, ['--version']).stdout)}; ` +
    'errors: three.js judge (30 mm shell, 1 kHz + every key, source normalized, output as decoded, nodes by name); ' +
    'bytes: rotation_data.mjs (meshopt views as compressed); ratio: rotclean B / peer B');
}

if (process.argv[1] && import.meta.url === pathToFileURL(path.resolve(process.argv[1])).href)
  process.exit(await main(process.argv.slice(2)));
