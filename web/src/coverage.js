// Honest uncertainty: how often the pointwise 99 % band of a cascade holds the
// truth, measured where the truth is known, and a plain sentence when a mode is
// over-confident (the band holds the truth less often than the floor of 95 %).
export const Z99 = 2.5758293035489004;
export const FLOOR = 0.95;

// Coverage of the cascade's 99 % band (Cascade.predict: latent + noise + upstream) over 500
// Monte Carlo runs of Cases 2.1/2.2 (seeds 1–5 × 100 runs; the fraction of the true map f on
// the 2000-point J grid inside mean ± z·σ, averaged over runs), measured with
// `cargo bench --bench case2_mc -- --coverage --runs 100 [--case 2.2]`.
export const CASE2_MEASURED = {
  '2.1': { full: 1.0, literal: 0.7559, diagonal: 0.9999, none: 1.0 },
  '2.2': { full: 0.9985, literal: 0.7382, diagonal: 0.9965, none: 0.9952 },
};
export const CASE2_RUNS = 500;
export const case2Command = (c) => `cargo bench --bench case2_mc -- --coverage --runs 100${c === '2.2' ? ' --case 2.2' : ''}`;
// The CPA case's band (Cascade.predict: variance = latent + noise + upstream, stage 0 carried
// through), `cargo bench --bench cpa`, seeds 0–4, both axes (the README's figures).
export const CPA_MEASURED = { none: '100 %', full: '99.7–100 %' };

// Fraction of points with |mean − truth| ≤ z·σ (σ² = the predictive variance, clamped at 0).
export function bandCoverage(mean, variance, truth, z = Z99) {
  let inside = 0;
  for (let i = 0; i < truth.length; i++) if (Math.abs(mean[i] - truth[i]) <= z * Math.sqrt(Math.max(0, variance[i]))) inside++;
  return truth.length ? inside / truth.length : NaN;
}

export const pct = (f) => `${(100 * f).toFixed(1)} %`;
export const overConfident = (f) => Number.isFinite(f) && f < FLOOR;

// The short sentence beside a mode's result: its measured Monte Carlo coverage on Case 2.
export function case2Sentence(c, mode) {
  const f = CASE2_MEASURED[c] && CASE2_MEASURED[c][mode];
  if (f === undefined) return '';
  return `${overConfident(f) ? 'Over-confident: its' : 'Its'} 99 % band held the truth at ${pct(f)} over ${CASE2_RUNS} runs of Case ${c}.`;
}
// The line under a table of such sentences: where the numbers come from.
export const case2Footnote = (c) => `99 % band coverage = fraction of the true map inside mean ± 2.576 σ; below ${pct(FLOOR)} a mode is over-confident. Monte Carlo values measured with ${case2Command(c)}.`;
