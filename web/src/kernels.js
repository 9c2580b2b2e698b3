// Kernel presets and the custom builder's data model. The kernel itself is always an API.md
// spec (the model file format); the builder edits one level of sum/product of leaves, and a
// JSON editor takes anything deeper.
export const LEAF_PARAMS = {
  se: ['variance', 'lengthscale'],
  rbf: ['variance', 'lengthscale'],
  matern32: ['variance', 'lengthscale'],
  matern52: ['variance', 'lengthscale'],
  periodic: ['variance', 'lengthscale', 'period'],
  linear: ['lengthscale'],
  constant: ['value'],
  white: ['variance'],
};
export const LEAF_TYPES = ['se', 'matern32', 'matern52', 'periodic', 'linear', 'constant', 'white'];
const TWO_PI = 2 * Math.PI;

// Typical calibration errors are ~1e-3 rad, hence a variance start of 1e-6 rad².
export function newLeaf(type, dims) {
  const d = dims.length;
  const per = (v) => (d === 1 ? v : Array(d).fill(v));
  const leaf = { type, dims: [...dims] };
  if (LEAF_PARAMS[type].includes('variance')) leaf.variance = type === 'white' ? 1e-8 : 1e-6;
  if (LEAF_PARAMS[type].includes('lengthscale')) leaf.lengthscale = per(1);
  if (type === 'periodic') { leaf.period = per(TWO_PI); leaf.fixed = ['period']; }
  if (type === 'constant') leaf.value = 1e-6;
  // Bounds in rad² / rad that suit angular sensor errors (the engine's generic default,
  // [1e-5, 1e5], excludes the 1e-6 rad² start).
  leaf.bounds = {};
  if (leaf.variance !== undefined) leaf.bounds.variance = type === 'white' ? [1e-16, 1e-4] : [1e-14, 1e-2];
  if (leaf.lengthscale !== undefined) leaf.bounds.lengthscale = [1e-2, 1e2];
  if (type === 'constant') leaf.bounds.value = [1e-14, 1e-2];
  return leaf;
}

export const PRESETS = {
  ptb: { label: 'PTB: periodic 2π on every angle', needsTeeth: false },
  cpa: { label: 'CPA: periodic 2π/n × periodic 2π', needsTeeth: true },
  se: { label: 'Squared exponential', needsTeeth: false },
  matern52: { label: 'Matérn 5/2', needsTeeth: false },
  custom: { label: 'Custom (builder / JSON)', needsTeeth: false },
};

// nDims input angles; the tooth count n sets the CPA's short period (the Hall signal repeats
// every tooth pitch, thesis §4.3). The second CPA factor's variance is fixed at 1 because a
// product's variances are not separately identifiable.
export function presetKernel(name, nDims, teeth = 50) {
  const all = Array.from({ length: nDims }, (_, i) => i);
  switch (name) {
    case 'ptb': return newLeaf('periodic', all);
    case 'cpa': {
      const tooth = newLeaf('periodic', [0]);
      tooth.period = TWO_PI / teeth;
      const rev = newLeaf('periodic', all);
      rev.variance = 1;
      rev.fixed = ['period', 'variance'];
      delete rev.bounds.variance;
      return { type: 'product', factors: [tooth, rev] };
    }
    case 'se': return newLeaf('se', all);
    case 'matern52': return newLeaf('matern52', all);
    default: return newLeaf('se', all);
  }
}

export function defaultNoise() {
  return { type: 'gaussian', variance: 1e-8, fixed: false, bounds: [1e-14, 1e-4] };
}
export function defaultOptimize() {
  return { restarts: 4, maxIter: 200, seed: 0 };
}

// Walk the spec's leaves with their JSON paths (e.g. "factors[1]").
export function leaves(spec, path = '') {
  if (spec.type === 'sum') return spec.terms.flatMap((t, i) => leaves(t, `${path}terms[${i}].`));
  if (spec.type === 'product') return spec.factors.flatMap((t, i) => leaves(t, `${path}factors[${i}].`));
  return [{ leaf: spec, path: path.replace(/\.$/, '') }];
}

// One level of sum/product is what the builder edits; deeper specs go to the JSON editor.
export function builderShape(spec) {
  if (spec.type === 'sum' || spec.type === 'product') {
    const children = spec.type === 'sum' ? spec.terms : spec.factors;
    if (children.every((c) => c.type !== 'sum' && c.type !== 'product')) return { combine: spec.type, leaves: children };
    return null;
  }
  return { combine: 'single', leaves: [spec] };
}

export function fromBuilder(combine, leafList) {
  if (combine === 'single' || leafList.length === 1) return leafList[0];
  return combine === 'sum' ? { type: 'sum', terms: leafList } : { type: 'product', factors: leafList };
}

export function clone(v) { return JSON.parse(JSON.stringify(v)); }
