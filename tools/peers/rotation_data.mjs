// Counts the rotation data of a glTF / GLB file from its JSON alone (no buffer is read), the way
// issue #3's comparison counts it, so every tool's output is measured by one independent rule:
//   - keys: over every animation channel whose target path is "rotation", the count of its
//     sampler's input (time) accessor (a CUBICSPLINE key counts once, like a LINEAR one);
//   - bytes: every accessor that is the output of a rotation sampler or its time input, each
//     accessor counted once (a time accessor shared with a translation channel still counts, it
//     is what the rotations play on), as count x element size (sparse: indices + values);
//     an accessor whose bufferView is meshopt-compressed (EXT_ or KHR_meshopt_compression)
//     counts instead the compressed byteLength of that bufferView's extension object, each such
//     bufferView once.
// Also says whether the figure is compressed ("no", "yes", "part") and how many counted
// compressed bufferViews also hold accessors that are not rotation data (their bytes are then
// in the figure too: meshopt compresses a bufferView as a whole).
//
// usage: node rotation_data.mjs FILE...   -> one JSON line per file; exit 2 on unreadable input.
// As a module: rotationData(json) on a parsed glTF JSON object, readGltfJson(path).
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const COMPONENT_BYTES = { 5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4 };
const TYPE_COMPONENTS = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4, MAT2: 4, MAT3: 9, MAT4: 16 };
const MESHOPT = ['EXT_meshopt_compression', 'KHR_meshopt_compression'];

// The JSON chunk of a GLB (magic "glTF", chunk 0 of type "JSON"), else the file parsed as text.
export function readGltfJson(path) {
  const bytes = readFileSync(path);
  if (bytes.length >= 20 && bytes.readUInt32LE(0) === 0x46546c67) {
    const length = bytes.readUInt32LE(12);
    if (bytes.readUInt32LE(16) !== 0x4e4f534a) throw new Error(`${path}: first GLB chunk is not JSON`);
    return JSON.parse(bytes.subarray(20, 20 + length).toString('utf8'));
  }
  return JSON.parse(bytes.toString('utf8'));
}

function accessorBytes(acc) {
  const comp = COMPONENT_BYTES[acc.componentType] ?? 0;
  const n = TYPE_COMPONENTS[acc.type] ?? 0;
  let bytes = acc.bufferView !== undefined ? acc.count * comp * n : 0;
  if (acc.sparse) {
    bytes += acc.sparse.count * (COMPONENT_BYTES[acc.sparse.indices.componentType] ?? 0);
    bytes += acc.sparse.count * comp * n;
  }
  return bytes;
}

function meshoptOf(view) {
  for (const name of MESHOPT) if (view?.extensions?.[name]) return view.extensions[name];
  return null;
}

// The bufferViews an accessor's bytes live in (its own, and a sparse one's index/value views).
function viewsOf(acc) {
  const v = [];
  if (acc.bufferView !== undefined) v.push(acc.bufferView);
  if (acc.sparse) v.push(acc.sparse.indices.bufferView, acc.sparse.values.bufferView);
  return v;
}

export function rotationData(json) {
  const accessors = json.accessors ?? [];
  const views = json.bufferViews ?? [];
  const rotationAccessors = new Set();
  let keys = 0, channels = 0, cubic = 0;
  const nodes = new Set();
  for (const anim of json.animations ?? []) {
    for (const ch of anim.channels ?? []) {
      if (ch.target?.path !== 'rotation') continue;
      const sampler = anim.samplers?.[ch.sampler];
      if (!sampler) continue;
      channels += 1;
      if (ch.target.node !== undefined) nodes.add(ch.target.node);
      if (sampler.interpolation === 'CUBICSPLINE') cubic += 1;
      keys += accessors[sampler.input]?.count ?? 0;
      rotationAccessors.add(sampler.input);
      rotationAccessors.add(sampler.output);
    }
  }
  let bytes = 0, plainBytes = 0, compressedBytes = 0;
  const compressedViews = new Set();
  for (const i of rotationAccessors) {
    const acc = accessors[i];
    if (!acc) continue;
    const compressed = viewsOf(acc).filter((v) => meshoptOf(views[v]));
    if (compressed.length === 0) {
      plainBytes += accessorBytes(acc);
      continue;
    }
    for (const v of compressed) compressedViews.add(v);
  }
  for (const v of compressedViews) compressedBytes += meshoptOf(views[v]).byteLength;
  bytes = plainBytes + compressedBytes;
  // Counted compressed views that also hold other accessors (their bytes are in the figure).
  let sharedViews = 0;
  for (const v of compressedViews) {
    const other = accessors.some((acc, i) => !rotationAccessors.has(i) && viewsOf(acc).includes(v));
    if (other) sharedViews += 1;
  }
  const compressed =
    compressedViews.size === 0 ? 'no' : plainBytes === 0 ? 'yes' : 'part';
  return {
    animations: (json.animations ?? []).length,
    rotation_channels: channels,
    cubicspline_channels: cubic,
    rotation_nodes: [...nodes].sort((a, b) => a - b),
    rotation_keys: keys,
    rotation_accessors: rotationAccessors.size,
    rotation_bytes: bytes,
    compressed,
    compressed_views: compressedViews.size,
    shared_compressed_views: sharedViews,
    extensions_used: json.extensionsUsed ?? [],
    extensions_required: json.extensionsRequired ?? [],
  };
}

if (process.argv[1] && import.meta.url === pathToFileURL(path.resolve(process.argv[1])).href) {
  const files = process.argv.slice(2);
  if (files.length === 0) {
    console.error('usage: node rotation_data.mjs FILE.gltf|FILE.glb ...');
    process.exit(2);
  }
  for (const file of files) {
    try {
      console.log(JSON.stringify({ file, ...rotationData(readGltfJson(file)) }));
    } catch (e) {
      console.error(`${file}: ${e.message}`);
      process.exit(2);
    }
  }
}
