// Model: per stage a kernel preset or a custom kernel (builder for one level of sum/product,
// JSON for anything deeper), initial values, bounds and fixed flags, noise, optimiser, and
// the propagation mode between stages (when the cascade is in this build).
import { state, set } from '../store.js';
import { has, quickWorker, coreCall } from '../compute.js';
import { status } from '../jobs.js';
import { updateStage, stageLabel, presetList } from '../datasets.js';
import { LEAF_TYPES, LEAF_PARAMS, newLeaf, builderShape, fromBuilder, leaves, clone, cachedPresets, loadCpaPreset, CUSTOM, CPA_CASCADE, CPA_CASCADE_LABEL } from '../kernels.js';
import { esc } from '../dom.js';

export const id = 'model';
export const title = 'Model';

export function render(root, app) {
  if (!state.stages.length) { root.innerHTML = `<section class="card"><p>Open a data set first (Data view).</p></section>`; return; }
  root.innerHTML = `
    <section class="card">
      <h2>Stages</h2>
      <p class="muted small">Each stage regresses the reading of the sensor above it on the sensor's own reading (thesis Algorithm 1).</p>
      <label>Propagation between stages
        <select id="propagation" ${has('fitCascade') ? '' : 'disabled'}>
          ${['full', 'literal', 'diagonal', 'none'].map((p) => `<option ${state.propagation === p ? 'selected' : ''}>${p}</option>`).join('')}
        </select></label>
      ${has('fitCascade') ? '' : '<span class="muted small">fitCascade is not in this build of pkg/: each stage is fitted as an independent GP.</span>'}
    </section>
    <div id="stage-cards"></div>`;
  const prop = root.querySelector('#propagation');
  prop.onchange = () => set({ propagation: prop.value, cascade: null });
  const cards = root.querySelector('#stage-cards');
  state.stages.forEach((s) => cards.appendChild(stageCard(s, app)));
}

function stageCard(stage, app) {
  const card = document.createElement('section');
  card.className = 'card';
  const nd = stage.inputs.length;
  const shape = builderShape(stage.kernel);
  const auto = isAuto(stage.optimize?.restarts ?? '');
  card.innerHTML = `
    <h2>${esc(stageLabel(stage))}</h2>
    <div class="row">
      <label>Kernel preset <select data-k="preset">${presetOptions(stage, nd)}</select></label>
      <label>Tooth count n <input type="number" min="1" step="1" data-k="teeth" value="${stage.teeth ?? ''}" placeholder="core default" class="w6"></label>
      <label>Engine <select data-k="engine">${['auto', 'dense', 'fourier', 'statespace'].map((e) => `<option ${(stage.engine || 'auto') === e ? 'selected' : ''}>${e}</option>`).join('')}</select></label>
    </div>
    <div class="muted small">Presets come from the core (kernelPresets, cpaPreset). Engine "auto": exact for the kernel, the cheapest for the number of rows (the Fourier engine for periodic products, the state-space engine for Matérn kernels on one input).${stage.preset === CPA_CASCADE ? ' The CPA cascade preset gives each output axis its own stage settings (cpaPreset({axis}).stages); the kernel below is axis 0’s — editing it makes the stage custom.' : ''}</div>
    <h3>Kernel</h3>
    ${shape ? builderHtml(shape, nd) : '<p class="muted small">Nested spec: edit it as JSON below.</p>'}
    <h3>Hyperparameters <span class="muted small">initial values, bounds (natural units) and fixed flags</span></h3>
    <table class="params"><thead><tr><th>leaf</th><th>name</th><th>initial value</th><th>lower</th><th>upper</th><th>fixed</th></tr></thead>
      <tbody>${paramRows(stage.kernel)}</tbody></table>
    <details><summary>Kernel JSON (the spec of pkg/README.md)</summary>
      <textarea data-k="json" rows="8" spellcheck="false">${esc(JSON.stringify(stage.kernel, null, 1))}</textarea>
      <button class="small" data-k="apply-json">Apply JSON</button> <span class="error small" data-k="json-error"></span>
    </details>
    <h3>Noise and optimiser</h3>
    <div class="row">
      <label>σn² initial (rad²) <input data-k="nv" value="${stage.noise.variance}"></label>
      <label>lower <input data-k="nlo" value="${stage.noise.bounds?.[0] ?? ''}" placeholder="from data"></label>
      <label>upper <input data-k="nhi" value="${stage.noise.bounds?.[1] ?? ''}" placeholder="from data"></label>
      <label><input type="checkbox" data-k="nfix" ${stage.noise.fixed ? 'checked' : ''}> fixed</label>
      <label title="Extra starts after the initial values: a whole number, or auto (restart until 'agree' starts reach the best optimum, at most 'max restarts')">restarts <input data-k="restarts" list="restart-choices-${stage.id}" size="5" value="${stage.optimize?.restarts ?? ''}"></label>
      <datalist id="restart-choices-${stage.id}"><option value="0"></option><option value="2"></option><option value="4"></option><option value="auto"></option></datalist>
      <label data-k="auto-only" ${auto ? '' : 'hidden'}>agree <input type="number" min="1" data-k="agree" value="${stage.optimize?.agree ?? 2}"></label>
      <label data-k="auto-only" ${auto ? '' : 'hidden'}>max restarts <input type="number" min="1" data-k="maxRestarts" value="${stage.optimize?.maxRestarts ?? 10}"></label>
      <label>max iter <input type="number" min="1" data-k="maxIter" value="${stage.optimize?.maxIter ?? ''}"></label>
      <label>seed <input type="number" min="0" data-k="seed" value="${stage.optimize?.seed ?? ''}"></label>
      <label title="Fits of at least twice as many rows run their starts on one row in k, at most this many (every k-th on the state-space engine, a random sample on the dense one), and refine on all rows (0: off; empty: 10000 state-space, 500 dense)">starts on ≤ rows <input type="number" min="0" data-k="subsample" value="${stage.optimize?.subsample ?? ''}" placeholder="auto"></label>
    </div>
    <div class="error small" data-k="error"></div>`;
  const q = (k) => card.querySelector(`[data-k="${k}"]`);
  const err = (m) => { q('error').textContent = m || ''; };
  const setKernel = async (kernel, extra = {}) => {
    try {
      await quickWorker.call('kernelInfo', { kernel }); // validates, names paths in its error
      updateStage(stage.id, { kernel, ...extra });
      app.rerender();
    } catch (e) { err(e.message); status(e.message, 'error'); }
  };
  // A preset's kernel, noise and optimizer from the core, for this stage's inputs and teeth.
  const applyPreset = async (preset, teeth) => {
    try {
      if (preset === CUSTOM) { updateStage(stage.id, { preset, teeth }); app.rerender(); return; }
      if (preset === CPA_CASCADE) {
        const p = await loadCpaPreset(coreCall, 0, teeth || undefined);
        const k = state.stages.indexOf(stage);
        const st = p.stages[k];
        updateStage(stage.id, { preset, teeth, kernel: st.kernel, noise: st.noise ?? stage.noise, optimize: st.optimize ?? stage.optimize });
        app.rerender();
        return;
      }
      const list = await presetList(nd, teeth || undefined);
      const p = list.find((x) => x.id === preset);
      if (!p) throw new Error(`preset ${preset}: not in the core's kernelPresets for ${nd} input${nd > 1 ? 's' : ''}`);
      await setKernel(p.kernel, { preset, teeth, noise: p.noise ?? stage.noise, optimize: p.optimize ?? stage.optimize });
    } catch (e) { err(e.message); status(e.message, 'error'); }
  };
  q('preset').onchange = () => applyPreset(q('preset').value, stage.teeth);
  q('teeth').onchange = () => {
    const text = q('teeth').value.trim();
    const teeth = text === '' ? null : Number(text);
    if (teeth !== null && !(Number.isInteger(teeth) && teeth >= 1)) { err('tooth count: expected a whole number ≥ 1'); return; }
    applyPreset(stage.preset, teeth);
  };
  q('engine').onchange = () => { updateStage(stage.id, { engine: q('engine').value }); app.rerender(); };
  q('apply-json').onclick = () => {
    let k;
    try { k = JSON.parse(q('json').value); } catch (e) { q('json-error').textContent = `JSON: ${e.message}`; return; }
    setKernel(k, { preset: 'custom' });
  };
  // Builder: combine mode, leaf types and dims, add/remove leaves.
  if (shape) {
    const rebuild = (mutate) => {
      const s = builderShape(clone(stage.kernel));
      mutate(s);
      setKernel(fromBuilder(s.combine, s.leaves), { preset: 'custom' });
    };
    const combine = card.querySelector('[data-b="combine"]');
    combine.onchange = () => rebuild((s) => { s.combine = combine.value; if (s.combine !== 'single' && s.leaves.length < 2) s.leaves.push(newLeaf('se', allDims(nd))); if (s.combine === 'single') s.leaves = s.leaves.slice(0, 1); });
    card.querySelectorAll('[data-b="type"]').forEach((sel) => {
      sel.onchange = () => rebuild((s) => { const i = Number(sel.dataset.i); s.leaves[i] = newLeaf(sel.value, s.leaves[i].dims || allDims(nd)); });
    });
    card.querySelectorAll('[data-b="dim"]').forEach((cb) => {
      cb.onchange = () => rebuild((s) => {
        const i = Number(cb.dataset.i);
        const dims = allDims(nd).filter((d) => card.querySelector(`[data-b="dim"][data-i="${i}"][data-d="${d}"]`).checked);
        if (!dims.length) throw new Error('a leaf needs at least one input dimension');
        s.leaves[i] = { ...newLeaf(s.leaves[i].type, dims), ...(s.leaves[i].variance !== undefined ? { variance: s.leaves[i].variance } : {}) };
      });
    });
    card.querySelectorAll('[data-b="remove"]').forEach((b) => {
      b.onclick = () => rebuild((s) => { s.leaves.splice(Number(b.dataset.i), 1); if (s.leaves.length === 1) s.combine = 'single'; });
    });
    const add = card.querySelector('[data-b="add"]');
    if (add) add.onclick = () => rebuild((s) => { if (s.combine === 'single') s.combine = 'sum'; s.leaves.push(newLeaf('se', allDims(nd))); });
  }
  // Hyperparameter table edits values, bounds and fixed flags in place.
  card.querySelectorAll('[data-p]').forEach((inp) => {
    inp.onchange = () => {
      const kernel = clone(stage.kernel);
      const { leaf } = leaves(kernel)[Number(inp.dataset.leaf)];
      const name = inp.dataset.name;
      try {
        if (inp.dataset.p === 'value') {
          const vals = inp.value.split(',').map((v) => parseNumber(v, `${name} value`));
          leaf[name] = vals.length === 1 ? vals[0] : vals;
        } else if (inp.dataset.p === 'lo' || inp.dataset.p === 'hi') {
          const row = card.querySelectorAll(`[data-leaf="${inp.dataset.leaf}"][data-name="${name}"]`);
          const lo = [...row].find((e) => e.dataset.p === 'lo').value.trim(), hi = [...row].find((e) => e.dataset.p === 'hi').value.trim();
          leaf.bounds = { ...(leaf.bounds || {}) };
          if (lo === '' && hi === '') delete leaf.bounds[name];
          else leaf.bounds[name] = [parseNumber(lo, `${name} lower bound`), parseNumber(hi, `${name} upper bound`)];
          if (!Object.keys(leaf.bounds).length) delete leaf.bounds;
        } else if (inp.dataset.p === 'fixed') {
          const fixed = new Set(leaf.fixed || []);
          if (inp.checked) fixed.add(name); else fixed.delete(name);
          leaf.fixed = [...fixed];
          if (!leaf.fixed.length) delete leaf.fixed;
        }
      } catch (e) { err(e.message); return; }
      setKernel(kernel, { preset: stage.preset === CPA_CASCADE ? CUSTOM : stage.preset });
    };
  });
  // Noise and optimiser.
  const onNoise = () => {
    try {
      // both bounds empty: the fit sets them from the data's scale
      const unset = q('nlo').value.trim() === '' && q('nhi').value.trim() === '';
      const noise = { type: 'gaussian', variance: parseNumber(q('nv').value, 'σn² initial'), fixed: q('nfix').checked,
        ...(unset ? {} : { bounds: [parseNumber(q('nlo').value, 'σn² lower'), parseNumber(q('nhi').value, 'σn² upper')] }) };
      const subsample = q('subsample').value.trim();
      const auto = isAuto(q('restarts').value);
      card.querySelectorAll('[data-k=auto-only]').forEach((e) => { e.hidden = !auto; });
      const restarts = auto
        ? { restarts: 'auto', agree: parseWhole(q('agree').value, 'agree', 1), maxRestarts: parseWhole(q('maxRestarts').value, 'max restarts', 1) }
        : { restarts: parseWhole(q('restarts').value, 'restarts', 0, ' or auto') };
      const optimize = { ...restarts, maxIter: parseWhole(q('maxIter').value, 'max iter'), seed: parseWhole(q('seed').value, 'seed'),
        ...(subsample === '' ? {} : { subsample: parseWhole(subsample, 'starts on ≤ rows') }) };
      updateStage(stage.id, { noise, optimize, ...(stage.preset === CPA_CASCADE ? { preset: CUSTOM } : {}) });
      err('');
    } catch (e) { err(e.message); }
  };
  ['nv', 'nlo', 'nhi', 'nfix', 'restarts', 'agree', 'maxRestarts', 'maxIter', 'seed', 'subsample'].forEach((k) => { q(k).onchange = onNoise; });
  return card;
}

// The core's presets for this stage's inputs (fetched once, then the view re-renders), the
// CPA cascade preset for a two-stage 2-DOF cascade, and custom.
function presetOptions(stage, nd) {
  const list = has('kernelPresets') ? cachedPresets(nd, stage.teeth || undefined) : [];
  if (list === null) presetList(nd, stage.teeth || undefined).then(() => set({})).catch((e) => status(e.message, 'error'));
  const opts = (list || []).map((p) => [p.id, p.label]);
  const twoDof = state.stages.length === 2 && state.stages.every((s) => s.inputs.length === 2);
  if (has('cpaPreset') && (twoDof || stage.preset === CPA_CASCADE)) opts.push([CPA_CASCADE, CPA_CASCADE_LABEL]);
  opts.push([CUSTOM, 'Custom (builder / JSON)']);
  if (!opts.some(([id]) => id === stage.preset)) opts.unshift([stage.preset, `${stage.preset} (not in this build's presets)`]);
  return opts.map(([id, lab]) => `<option value="${esc(id)}" ${stage.preset === id ? 'selected' : ''}>${esc(lab)}</option>`).join('');
}

const allDims = (nd) => Array.from({ length: nd }, (_, i) => i);

function builderHtml(shape, nd) {
  return `<div class="builder">
    <label>Combine <select data-b="combine">${['single', 'sum', 'product'].map((c) => `<option ${shape.combine === c ? 'selected' : ''}>${c}</option>`).join('')}</select></label>
    ${shape.leaves.map((leaf, i) => `<div class="leaf">
      <select data-b="type" data-i="${i}">${LEAF_TYPES.map((t) => `<option ${leaf.type === t ? 'selected' : ''}>${t}</option>`).join('')}</select>
      dims ${allDims(nd).map((d) => `<label><input type="checkbox" data-b="dim" data-i="${i}" data-d="${d}" ${(leaf.dims || allDims(nd)).includes(d) ? 'checked' : ''}>x${d + 1}</label>`).join(' ')}
      ${shape.leaves.length > 1 ? `<button class="small" data-b="remove" data-i="${i}">remove</button>` : ''}
    </div>`).join('')}
    <button class="small" data-b="add">+ term</button>
  </div>`;
}

function paramRows(kernel) {
  return leaves(kernel).map(({ leaf, path }, li) => (LEAF_PARAMS[leaf.type] || []).map((name) => {
    const v = leaf[name];
    const b = leaf.bounds?.[name];
    const fixed = (leaf.fixed || []).includes(name);
    return `<tr><td>${esc(path || '(root)')} ${esc(leaf.type)}</td><td>${name}</td>
      <td><input data-p="value" data-leaf="${li}" data-name="${name}" value="${v === undefined ? '' : esc(Array.isArray(v) ? v.join(', ') : v)}"></td>
      <td><input data-p="lo" data-leaf="${li}" data-name="${name}" value="${b ? b[0] : ''}" placeholder="from data"></td>
      <td><input data-p="hi" data-leaf="${li}" data-name="${name}" value="${b ? b[1] : ''}" placeholder="from data"></td>
      <td><input type="checkbox" data-p="fixed" data-leaf="${li}" data-name="${name}" ${fixed ? 'checked' : ''}></td></tr>`;
  }).join('')).join('');
}

function parseNumber(text, what) {
  const v = Number(String(text).trim());
  if (String(text).trim() === '' || !Number.isFinite(v)) throw new Error(`${what}: expected a finite number, found "${text}"`);
  return v;
}
// A whole number ≥ `min`; `or` names what else the field takes ("or auto").
function parseWhole(text, what, min = 0, or = '') {
  const v = Number(String(text).trim());
  if (String(text).trim() === '' || !Number.isInteger(v) || v < min) throw new Error(`${what}: expected a whole number ≥ ${min}${or}, found "${text}"`);
  return v;
}

// "auto" restarts: ask until `agree` starts reach the best optimum (the core's spec).
const isAuto = (text) => String(text).trim().toLowerCase() === 'auto';
