#!/usr/bin/env python3
# A second generator of issue 10's clip, independent of rotclean_gen's code and choices, so a
# speed or size figure can be checked on a clip rotclean was not tuned on: a binary tree of N
# joints with 10 cm bones, R Hz, S seconds; per joint three sinusoids per Euler axis (XYZ
# order) plus Gaussian noise of 0.002 rad per key; the sign toggles every 97 keys (runs of
# negated keys; --flip single negates every 97th key alone); one time accessor per channel
# (--shared-times: one for all); a root translation track. Python 3 only, no packages.
#
#   python3 tools/bench/indgen.py --seconds 60 -o ind60.glb      # 432,060 rotation keys
import json, math, random, struct, sys, argparse

ap = argparse.ArgumentParser()
ap.add_argument('--joints', type=int, default=60)
ap.add_argument('--rate', type=float, default=120)
ap.add_argument('--seconds', type=float, default=60)
ap.add_argument('--seed', type=int, default=7)
ap.add_argument('--shared-times', action='store_true')
ap.add_argument('--flip', choices=['runs', 'single'], default='runs')
ap.add_argument('-o', required=True)
a = ap.parse_args()
rng = random.Random(a.seed)
n = int(a.seconds * a.rate) + 1
times = [k / a.rate for k in range(n)]

def qmul(p, q):
    px, py, pz, pw = p; qx, qy, qz, qw = q
    return (pw*qx + px*qw + py*qz - pz*qy, pw*qy - px*qz + py*qw + pz*qx,
            pw*qz + px*qy - py*qx + pz*qw, pw*qw - px*qx - py*qy - pz*qz)

def axis(i, ang):
    s, c = math.sin(ang / 2), math.cos(ang / 2)
    v = [0.0, 0.0, 0.0]; v[i] = s
    return (v[0], v[1], v[2], c)

bin_ = bytearray(); views = []; accs = []
def add(data_fmt, values, count, typ, minmax=None):
    while len(bin_) % 4: bin_.append(0)
    off = len(bin_)
    bin_.extend(struct.pack('<%d%s' % (len(values), data_fmt), *values))
    views.append({'buffer': 0, 'byteOffset': off, 'byteLength': len(bin_) - off})
    acc = {'bufferView': len(views) - 1, 'componentType': 5126, 'count': count, 'type': typ}
    if minmax: acc['min'], acc['max'] = minmax
    accs.append(acc)
    return len(accs) - 1

nodes = []
for j in range(a.joints):
    node = {'name': 'bone%02d' % j}
    if j == 0:
        node['translation'] = [0, 1.0, 0]
    else:
        th = rng.uniform(0, 2 * math.pi); ph = rng.uniform(0.2, 1.2)
        node['translation'] = [0.1 * math.sin(ph) * math.cos(th), 0.1 * math.cos(ph) * (1 if j % 2 else -1),
                               0.1 * math.sin(ph) * math.sin(th)]
    nodes.append(node)
for j in range(1, a.joints):
    nodes[(j - 1) // 2].setdefault('children', []).append(j)

samplers = []; channels = []
shared_in = add('f', times, n, 'SCALAR', ([times[0]], [times[-1]])) if a.shared_times else None
for j in range(a.joints):
    terms = [[(rng.uniform(0.05, 0.35), rng.uniform(0.2, 2.5), rng.uniform(0, 6.3)) for _ in range(3)] for _ in range(3)]
    vals = []
    for k, t in enumerate(times):
        e = [sum(A * math.sin(2 * math.pi * f * t + p) for A, f, p in terms[ax]) + rng.gauss(0, 0.002) for ax in range(3)]
        q = qmul(qmul(axis(0, e[0]), axis(1, e[1])), axis(2, e[2]))
        neg = ((k // 97) % 2 == 1) if a.flip == 'runs' else (k % 97 == 96)
        if neg: q = tuple(-c for c in q)
        vals.extend(q)
    inp = shared_in if a.shared_times else add('f', times, n, 'SCALAR', ([times[0]], [times[-1]]))
    out = add('f', vals, n, 'VEC4')
    samplers.append({'input': inp, 'output': out, 'interpolation': 'LINEAR'})
    channels.append({'sampler': len(samplers) - 1, 'target': {'node': j, 'path': 'rotation'}})
tr = []
for t in times: tr.extend([0.5 * t, 1.0 + 0.03 * math.sin(3 * t), 0.05 * math.cos(t)])
inp = shared_in if a.shared_times else add('f', times, n, 'SCALAR', ([times[0]], [times[-1]]))
samplers.append({'input': inp, 'output': add('f', tr, n, 'VEC3'), 'interpolation': 'LINEAR'})
channels.append({'sampler': len(samplers) - 1, 'target': {'node': 0, 'path': 'translation'}})

gltf = {'asset': {'version': '2.0', 'generator': 'indgen.py'}, 'scene': 0, 'scenes': [{'nodes': [0]}],
        'nodes': nodes, 'animations': [{'name': 'clip', 'samplers': samplers, 'channels': channels}],
        'accessors': accs, 'bufferViews': views, 'buffers': [{'byteLength': len(bin_)}]}
js = json.dumps(gltf, separators=(',', ':')).encode()
js += b' ' * ((4 - len(js) % 4) % 4)
while len(bin_) % 4: bin_.append(0)
total = 12 + 8 + len(js) + 8 + len(bin_)
with open(a.o, 'wb') as f:
    f.write(struct.pack('<III', 0x46546C67, 2, total))
    f.write(struct.pack('<II', len(js), 0x4E4F534A)); f.write(js)
    f.write(struct.pack('<II', len(bin_), 0x004E4942)); f.write(bin_)
