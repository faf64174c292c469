// Plays two glTF files with three.js's own GLTFLoader and AnimationMixer (a real web player,
// independent of rotclean's code) and measures how far apart they are, as rotclean's metric
// defines it: every node carries virtual vertices at a shell distance (model space) along its
// local +-x, +-y, +-z axes; the error is their largest displacement in model space, in mm. Also
// reports the largest local rotation angle (degrees) between matching nodes.
//
// usage: node compare.mjs ORIGINAL MODIFIED [--rate HZ] [--shell-mm MM] [--normalize-original]
//                         [--pair-by-name]
// Times: a uniform grid at --rate (1 kHz default) plus every key time of both clips.
// --normalize-original: play the ORIGINAL as the spec means it: its rotation keys normalized
// before they are blended (three.js would slerp them as decoded) and every node's quaternion
// normalized after the mixer sets it (rest rotations too). The MODIFIED file is always played exactly as
// three.js plays it, keys as decoded and never renormalized: a key of length 1 + e makes three's
// compose() build I + |q|^2 (R - I), a distortion of everything below the node, and that is part
// of the error a user sees.
// Prints one JSON object: {"animations": [{name, index, duration, max_object_mm, max_angle_deg,
// worst_node, worst_time}], "max_object_mm", "max_angle_deg"}. Nodes are matched by scene
// traversal order (worst_node is that order), animations by name (else index).
// --pair-by-name: pair nodes by name instead (a name unique in both scenes), for a MODIFIED file
// whose tool added, dropped or reordered nodes (gltfpack does); the output then also lists
// "unpaired": the names of ORIGINAL's nodes with no partner (unnamed objects are not listed).
// Exit 2 on usage or load errors.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
// EXT_meshopt_compression: three's loader refuses compressed files unless a decoder is set (the
// WebAssembly build of meshoptimizer that three ships; independent of Debian's libmeshoptimizer).
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';
import { readFile } from 'node:fs/promises';
import path from 'node:path';

// three's FileLoader (used for data: URIs) reports progress with a DOM ProgressEvent.
globalThis.ProgressEvent ??= class ProgressEvent extends Event {
  constructor(type, init = {}) { super(type); Object.assign(this, init); }
};

const args = process.argv.slice(2);
const files = [];
let rate = 1000;
let shellMm = 30;
let normalizeOriginal = false;
let pairByName = false;
for (let i = 0; i < args.length; ++i) {
  if (args[i] === '--rate') rate = Number(args[++i]);
  else if (args[i] === '--shell-mm') shellMm = Number(args[++i]);
  else if (args[i] === '--normalize-original') normalizeOriginal = true;
  else if (args[i] === '--pair-by-name') pairByName = true;
  else files.push(args[i]);
}
if (files.length !== 2 || !(rate > 0) || !(shellMm > 0)) {
  console.error('usage: node compare.mjs ORIGINAL MODIFIED [--rate HZ] [--shell-mm MM] [--normalize-original] [--pair-by-name]');
  process.exit(2);
}

// Textures are irrelevant to animation: never decode images (Node has no DOM to do it).
function makeLoader(file) {
  const loader = new GLTFLoader();
  loader.setMeshoptDecoder(MeshoptDecoder);
  loader.register(() => ({ name: 'rotclean_no_textures', loadTexture: () => Promise.resolve(new THREE.Texture()) }));
  const dir = path.dirname(path.resolve(file));
  return { loader, dir };
}

async function load(file) {
  const { loader, dir } = makeLoader(file);
  const bytes = await readFile(file);
  let data = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  if (!file.toLowerCase().endsWith('.glb')) {
    // Inline external buffers as data: URIs so the loader needs no file fetches.
    const json = JSON.parse(bytes.toString('utf8'));
    for (const b of json.buffers || []) {
      if (b.uri && !b.uri.startsWith('data:')) {
        const bin = await readFile(path.resolve(dir, decodeURIComponent(b.uri)));
        b.uri = 'data:application/octet-stream;base64,' + bin.toString('base64');
      }
    }
    for (const img of json.images || []) delete img.uri;  // never fetched: textures are stubbed
    data = JSON.stringify(json);
  }
  return new Promise((resolve, reject) => loader.parse(data, '', resolve, reject));
}

// Nodes are paired by scene traversal order (both files have the same hierarchy). three's
// parser.associations cannot be used for this: meshes that share one glTF mesh share one entry.
function nodeMap(gltf) {
  const byIndex = new Map();
  let i = 0;
  gltf.scene.traverse((o) => { byIndex.set(i++, o); });
  return byIndex;
}

function normalizeKeys(clip) {
  for (const track of clip.tracks) {
    if (track.ValueTypeName !== 'quaternion') continue;
    const v = track.values;
    const stride = track.getValueSize();  // 4, or 12 for CUBICSPLINE (tangents, value, tangents)
    for (let i = 0; i < v.length; i += 4) {
      if (stride !== 4 && Math.floor(i / 4) % 3 !== 1) continue;  // only the values
      const len = Math.hypot(v[i], v[i + 1], v[i + 2], v[i + 3]);
      if (len > 0) for (let k = 0; k < 4; ++k) v[i + k] /= len;
    }
  }
}

function setup(gltf, clip) {
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  return mixer;
}

// The uniform grid plus every key time of both clips (where a player shows a decoded key as is),
// sorted and without repeats. setTime is absolute for a LoopOnce action, so any order works.
function sampleTimes(clipA, clipB, duration) {
  const steps = Math.max(1, Math.ceil(duration * rate));
  const times = [];
  for (let i = 0; i <= steps; ++i) times.push(Math.min(duration, (i * duration) / steps));
  for (const clip of [clipA, clipB]) for (const track of clip.tracks) for (const t of track.times) times.push(Math.min(duration, t));
  times.sort((x, y) => x - y);
  return times.filter((t, i) => i === 0 || t !== times[i - 1]);
}

const [a, b] = await Promise.all(files.map((f) => load(f).catch((e) => {
  console.error(`${f}: ${e.message || e}`);
  process.exit(2);
})));
// By name: A's index -> B's object with the same name, each name unique in both scenes.
function pairedByName(mapA, mapB) {
  const count = (m) => {
    const c = new Map();
    for (const o of m.values()) if (o.name) c.set(o.name, (c.get(o.name) ?? 0) + 1);
    return c;
  };
  const ca = count(mapA), cb = count(mapB);
  const byName = new Map([...mapB.values()].filter((o) => cb.get(o.name) === 1).map((o) => [o.name, o]));
  const paired = new Map(), unpaired = [];
  for (const [index, o] of mapA) {
    if (!o.name) continue;
    if (ca.get(o.name) === 1 && byName.has(o.name)) paired.set(index, byName.get(o.name));
    else unpaired.push(o.name);
  }
  return { paired, unpaired };
}

const nodesA = nodeMap(a);
const byName = pairByName ? pairedByName(nodesA, nodeMap(b)) : null;
const nodesB = byName ? byName.paired : nodeMap(b);
const shell = shellMm / 1000;
const result = { animations: [], max_object_mm: 0, max_angle_deg: 0 };
const qa = new THREE.Quaternion(), qb = new THREE.Quaternion();
if (byName) result.unpaired = byName.unpaired;
const axes = [];
for (const s of [1, -1]) for (let k = 0; k < 3; ++k) { const v = [0, 0, 0]; v[k] = s; axes.push(v); }
const pa = new THREE.Vector3(), pb = new THREE.Vector3(), col = new THREE.Vector3();

for (let ai = 0; ai < a.animations.length; ++ai) {
  const clipA = a.animations[ai];
  const clipB = b.animations.find((c) => clipA.name && c.name === clipA.name) || b.animations[ai];
  if (!clipB) continue;
  if (normalizeOriginal) normalizeKeys(clipA);
  const mixA = setup(a, clipA), mixB = setup(b, clipB);
  const duration = Math.max(clipA.duration, clipB.duration);
  const entry = { name: clipA.name, index: ai, duration, max_object_mm: 0, max_angle_deg: 0, worst_node: -1, worst_time: 0 };
  for (const t of sampleTimes(clipA, clipB, duration)) {
    mixA.setTime(t); mixB.setTime(t);
    if (normalizeOriginal) for (const o of nodesA.values()) o.quaternion.normalize();
    a.scene.updateMatrixWorld(true); b.scene.updateMatrixWorld(true);
    for (const [index, oa] of nodesA) {
      const ob = nodesB.get(index);
      if (!ob) continue;
      const ma = oa.matrixWorld, mb = ob.matrixWorld;
      for (const v of axes) {
        const k = v.findIndex((c) => c !== 0);
        col.setFromMatrixColumn(ma, k);
        const len = col.length();
        if (!(len > 0)) continue;
        pa.set(v[0], v[1], v[2]).multiplyScalar(shell / len);
        pb.copy(pa);
        pa.applyMatrix4(ma); pb.applyMatrix4(mb);
        const mm = pa.distanceTo(pb) * 1000;
        if (mm > entry.max_object_mm) { entry.max_object_mm = mm; entry.worst_node = index; entry.worst_time = t; }
      }
      // 2 acos|dot| in a form that stays accurate near zero: |a - s b| = 2 sin(angle / 4) and
      // |a + s b| = 2 cos(angle / 4) for unit quaternions, so angle = 4 atan2(|a - s b|, |a + s b|).
      // The rotations' angle: both made unit first (a decoded key's length is no rotation; what
      // it does to the subtree is in the millimetres above).
      qa.copy(oa.quaternion).normalize();
      qb.copy(ob.quaternion).normalize();
      const s = qa.dot(qb) < 0 ? -1 : 1;
      const dm = Math.hypot(qa.x - s * qb.x, qa.y - s * qb.y, qa.z - s * qb.z, qa.w - s * qb.w);
      const dp = Math.hypot(qa.x + s * qb.x, qa.y + s * qb.y, qa.z + s * qb.z, qa.w + s * qb.w);
      const deg = (4 * Math.atan2(dm, dp) * 180) / Math.PI;
      if (deg > entry.max_angle_deg) entry.max_angle_deg = deg;
    }
  }
  result.animations.push(entry);
  result.max_object_mm = Math.max(result.max_object_mm, entry.max_object_mm);
  result.max_angle_deg = Math.max(result.max_angle_deg, entry.max_angle_deg);
  mixA.stopAllAction(); mixB.stopAllAction();
}
console.log(JSON.stringify(result));
