// Kinematics of the optical position sensor (OPS): principal cases A–D of the spot and the
// det(G_opt) map with its singular band, from the OPS API when this build of pkg/ has it.
import { has, engine } from '../app.js';
import { linePlot, heatmap, color } from '../plot.js';
import { esc } from '../dom.js';

export const id = 'kinematics';
export const title = 'Kinematics';
export const needs = ['opsDefaultGeometry', 'principalCase', 'gainDeterminantMap'];

export function render(root) {
  const missing = needs.filter((n) => !has(n));
  if (missing.length) {
    root.innerHTML = `<section class="card"><h2>Kinematics</h2><p class="muted">Not available in this build: ${missing.map((m) => `<code>${m}</code>`).join(', ')} ${missing.length > 1 ? 'are' : 'is'} not in pkg/cascal.js.</p></section>`;
    return;
  }
  root.innerHTML = `<section class="card"><h2>OPS kinematics</h2><div class="muted small" id="kin-note">default geometry (opsDefaultGeometry)</div></section>
    <section class="card two"><div id="kin-cases"></div><div id="kin-det"></div></section>`;
  draw(root).catch((e) => { root.querySelector('#kin-note').innerHTML = `<span class="error">${esc(e.message)}</span>`; });
}

async function draw(root) {
  const call = (fn, ...args) => engine.call('call', { fn, args });
  const geometry = await call('opsDefaultGeometry');
  const cases = [];
  for (const c of ['A', 'B', 'C', 'D']) cases.push(await call('principalCase', geometry, c, 200));
  // Each case is its own curve in the detector plane: draw them on one scatter-style plot.
  const xs = cases.flatMap((p) => Array.from(p.x));
  const order = xs.map((x, i) => [x, i]).sort((a, b) => a[0] - b[0]);
  let offset = 0;
  const owner = [];
  cases.forEach((p, k) => { for (let i = 0; i < p.x.length; i++) owner.push([k, i]); offset += p.x.length; });
  const data = [order.map((o) => o[0]), ...cases.map((p, k) => order.map(([, j]) => (owner[j][0] === k ? p.y[owner[j][1]] : null)))];
  linePlot(root.querySelector('#kin-cases'), { id: 'ops-cases', title: 'Principal cases A–D of the OPS spot', xLabel: 'x on detector', yLabel: 'y on detector', series: ['A', 'B', 'C', 'D'].map((c, i) => ({ label: `case ${c}`, stroke: color(i), points: true, size: 3 })), data });
  const n = 80;
  const phiZ = Array.from({ length: n }, (_, i) => -Math.PI + (2 * Math.PI * i) / (n - 1));
  const phiX = Array.from({ length: n }, (_, i) => -Math.PI / 2 + (Math.PI * i) / (n - 1));
  const map = await call('gainDeterminantMap', geometry, { phiZ, phiX });
  // map.det is row-major with φz outer: transpose to rows of φx for the heatmap.
  const vals = new Float64Array(n * n);
  for (let a = 0; a < n; a++) for (let b = 0; b < n; b++) vals[b * n + a] = map.det[a * n + b];
  heatmap(root.querySelector('#kin-det'), { id: 'ops-det', title: 'det(G_opt) over (φz, φx)', xLabel: 'φz (rad)', yLabel: 'φx (rad)', zLabel: 'det G', x: phiZ, y: phiX, values: vals });
}
