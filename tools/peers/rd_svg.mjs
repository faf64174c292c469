// The picture of one rig in rate_distortion.mjs: rotation bytes (y, log) against error in mm
// (x, log). rotclean's curve is its bytes at each budget of a sweep (as its report counts them,
// plain storage); each peer setting is a filled square at (its three.js error, its bytes), joined
// by a dashed line to the rotclean output made at that error (a hollow circle at rotclean's own
// three.js error and its bytes, --meshopt against -cc). Plain SVG 1.1.
const COLORS = { gltfpack: '#d62728', 'gltfpack-af0': '#2ca02c', 'gltf-transform': '#9467bd', 'gltfpack-cc': '#ff7f0e' };
const CURVE = '#1f77b4';
const W = 1160, H = 600, BOX = { x: 90, y: 80, w: 620, h: 440 };

const esc = (s) => String(s).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;').replace(/'/g, '&apos;');
const f1 = (v) => v.toFixed(1);
const general = (v) => (v >= 1e4 ? v.toFixed(0) : String(Number(v.toPrecision(4))));

function decades(values) {
  const pos = values.filter((v) => v > 0 && Number.isFinite(v));
  if (!pos.length) return [1, 10];
  const lo = 10 ** Math.floor(Math.log10(Math.min(...pos)));
  let hi = 10 ** Math.ceil(Math.log10(Math.max(...pos)));
  if (hi <= lo) hi = lo * 10;
  return [lo, hi];
}

function axes(x0, x1, y0, y1) {
  const lx = (v) => Math.log10(Math.max(v, x0));
  const ly = (v) => Math.log10(Math.max(v, y0));
  return {
    px: (v) => BOX.x + ((lx(v) - Math.log10(x0)) / (Math.log10(x1) - Math.log10(x0))) * BOX.w,
    py: (v) => BOX.y + BOX.h - ((ly(v) - Math.log10(y0)) / (Math.log10(y1) - Math.log10(y0))) * BOX.h,
  };
}

function frame(a, x0, x1, y0, y1) {
  const out = [`<rect x='${BOX.x}' y='${BOX.y}' width='${BOX.w}' height='${BOX.h}' fill='#fcfcfc' stroke='#888'/>`];
  for (let x = x0; x <= x1 * 1.0001; x *= 10) {
    const X = f1(a.px(x));
    out.push(`<line x1='${X}' y1='${BOX.y}' x2='${X}' y2='${BOX.y + BOX.h}' stroke='#e4e4e4'/>` +
      `<text x='${X}' y='${BOX.y + BOX.h + 14}' text-anchor='middle' font-size='11'>${general(x)}</text>`);
  }
  for (let y = y0; y <= y1 * 1.0001; y *= 10) {
    const Y = f1(a.py(y));
    out.push(`<line x1='${BOX.x}' y1='${Y}' x2='${BOX.x + BOX.w}' y2='${Y}' stroke='#e4e4e4'/>` +
      `<text x='${BOX.x - 5}' y='${f1(a.py(y) + 4)}' text-anchor='end' font-size='11'>${general(y)}</text>`);
  }
  out.push(`<text x='${BOX.x + BOX.w / 2}' y='${BOX.y + BOX.h + 32}' text-anchor='middle' font-size='12' fill='#444'>error (mm, log): budget for the curve, three.js-judged for the markers</text>`);
  const ly = BOX.y + BOX.h / 2;
  out.push(`<text x='30' y='${ly}' text-anchor='middle' font-size='12' fill='#444' transform='rotate(-90 30 ${ly})'>rotation bytes (log)</text>`);
  return out;
}

export function rdSvg({ title, curve, rows, sweep }) {
  const ok = rows.filter((r) => r.status === 'ok');
  const xs = [...curve.map((p) => p.budget_mm), ...ok.flatMap((r) => [r.peer_mm, r.rotclean_mm, r.budget_mm])];
  const ys = [...curve.map((p) => p.bytes), ...ok.flatMap((r) => [r.peer_bytes, r.rotclean_bytes])];
  const [x0, x1] = decades(xs), [y0, y1] = decades(ys);
  const a = axes(x0, x1, y0, y1);
  const out = [`<?xml version='1.0' encoding='UTF-8'?>`,
    `<svg xmlns='http://www.w3.org/2000/svg' width='${W}' height='${H}' viewBox='0 0 ${W} ${H}' font-family='DejaVu Sans, Arial, sans-serif'>`,
    `<rect width='100%' height='100%' fill='white'/>`,
    `<text x='20' y='28' font-size='18' font-weight='bold'>${esc(title)}</text>`,
    `<text x='20' y='48' font-size='12' fill='#444'>virtual vertices at 30 mm from every joint; three.js judge at 1 kHz plus every key; ratio = rotclean bytes / peer bytes</text>`,
    ...frame(a, x0, x1, y0, y1)];
  const pts = curve.map((p) => `${f1(a.px(p.budget_mm))},${f1(a.py(Math.max(p.bytes, 1)))}`).join(' ');
  out.push(`<polyline fill='none' stroke='${CURVE}' stroke-width='2' points='${pts}'/>`);
  for (const p of curve) out.push(`<circle cx='${f1(a.px(p.budget_mm))}' cy='${f1(a.py(Math.max(p.bytes, 1)))}' r='3' fill='${CURVE}'/>`);
  for (const r of ok) {
    const c = COLORS[r.peer] ?? '#333';
    const PX = a.px(r.peer_mm), PY = a.py(r.peer_bytes), RX = a.px(r.rotclean_mm), RY = a.py(r.rotclean_bytes);
    out.push(`<line x1='${f1(PX)}' y1='${f1(PY)}' x2='${f1(RX)}' y2='${f1(RY)}' stroke='${c}' stroke-dasharray='4 3'/>`,
      `<rect x='${f1(PX - 5)}' y='${f1(PY - 5)}' width='10' height='10' fill='${c}'/>`,
      `<circle cx='${f1(RX)}' cy='${f1(RY)}' r='5' fill='white' stroke='${c}' stroke-width='2'/>`);
  }
  // Legend and the pairs' figures on the right.
  let y = BOX.y + 10;
  const lx = BOX.x + BOX.w + 20;
  out.push(`<line x1='${lx}' y1='${y}' x2='${lx + 24}' y2='${y}' stroke='${CURVE}' stroke-width='2'/>` +
    `<text x='${lx + 30}' y='${y + 4}' font-size='12'>rotclean ${sweep ? 'sweep' : 'clean'} (plain, report bytes)</text>`);
  for (const r of rows) {
    y += 44;
    const c = COLORS[r.peer] ?? '#333';
    out.push(`<rect x='${lx + 7}' y='${y - 5}' width='10' height='10' fill='${c}'/>` +
      `<text x='${lx + 30}' y='${y + 4}' font-size='12' font-weight='bold'>${esc(r.label)}</text>`);
    const text = r.status !== 'ok' ? r.status
      : `${general(r.peer_mm)} mm, ${r.peer_bytes} B; rotclean ${r.rotclean_bytes} B (${r.ratio == null ? '-' : r.ratio.toFixed(2) + 'x'})${r.verdict.length ? ' ' + r.verdict.join(' ') : ''}`;
    out.push(`<text x='${lx + 30}' y='${y + 20}' font-size='10' fill='#444'>${esc(text)}</text>`);
  }
  y += 40;
  out.push(`<circle cx='${lx + 12}' cy='${y}' r='5' fill='white' stroke='#333' stroke-width='2'/>` +
    `<text x='${lx + 30}' y='${y + 4}' font-size='11' fill='#444'>rotclean at the peer's error</text>`);
  out.push('</svg>', '');
  return out.join('\n');
}
