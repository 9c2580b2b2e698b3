//! Property tests (proptest, native only): random kernel trees give symmetric positive
//! semi-definite Gram matrices; analytic gradients (kernel and log marginal likelihood) match
//! central differences; closed-form spectra integrate to the kernel variance; JSON round trips
//! of kernel specs and fitted models are exact; a cascade whose upper stage has no uncertainty
//! equals a direct fit. Case counts are set per block so the whole file runs in seconds.

use cascal::cascade::CascadeRequest;
use cascal::gp::{FitOptions, GpModel, Mean, Noise};
use cascal::kernels::{kernel_matrix_symmetric, parse_kernel, KernelExt};
use cascal::optimize::OptimizeOptions;
use cascal::spectra::{kernel_psd, KernelPsdOptions};
use cascal::Points;
use proptest::prelude::*;
use serde_json::{json, Value};
use std::f64::consts::PI;

/// Input dimensions of the random trees.
const D: usize = 3;

fn exp_list(logs: &[f64], n: usize, per_dim: bool, scale: f64) -> Value {
    if per_dim {
        json!(logs[..n].iter().map(|v| scale * v.exp()).collect::<Vec<_>>())
    } else {
        json!(scale * logs[0].exp())
    }
}

/// A random leaf over `d` input dimensions: random type from `types`, random active dims
/// (or all), scalar or per-dimension lengthscales/periods, log-uniform hyperparameters within
/// e^±`spread` of 1 (inside the default bounds [1e-5, 1e5]).
fn leaf(types: &'static [&'static str], d: usize, spread: f64) -> BoxedStrategy<Value> {
    let dims = prop::option::of(prop::sample::subsequence((0..d).collect::<Vec<usize>>(), 1..=d));
    (
        prop::sample::select(types),
        dims,
        any::<bool>(),
        prop::collection::vec(-spread..spread, d),
        prop::collection::vec(-spread..spread, d),
        prop::collection::vec(-spread..spread, 2),
    )
        .prop_map(move |(ty, dims, per_dim, ls, per, s)| {
            let n = dims.as_ref().map_or(d, Vec::len);
            let mut o = json!({"type": ty});
            if let Some(dm) = &dims {
                o["dims"] = json!(dm);
            }
            match ty {
                "se" | "matern12" | "matern32" | "matern52" => {
                    o["variance"] = json!(s[0].exp());
                    o["lengthscale"] = exp_list(&ls, n, per_dim, 1.0);
                }
                "rq" => {
                    o["variance"] = json!(s[0].exp());
                    o["lengthscale"] = exp_list(&ls, n, per_dim, 1.0);
                    o["alpha"] = json!((2.0 * s[1]).exp());
                }
                "periodic" => {
                    o["variance"] = json!(s[0].exp());
                    o["lengthscale"] = exp_list(&ls, n, per_dim, 1.0);
                    o["period"] = exp_list(&per, n, per_dim, 2.0);
                }
                "linear" => o["lengthscale"] = exp_list(&ls, n, per_dim, 1.0),
                "constant" => o["value"] = json!(s[1].exp()),
                "white" => o["variance"] = json!(0.1 * s[1].exp()),
                _ => unreachable!(),
            }
            o
        })
        .boxed()
}

const ALL: &[&str] =
    &["se", "matern12", "matern32", "matern52", "rq", "periodic", "linear", "constant", "white"];

/// Random trees of sums and products (depth ≤ 3, ≤ 4 children).
fn tree(types: &'static [&'static str], d: usize, spread: f64) -> BoxedStrategy<Value> {
    leaf(types, d, spread)
        .prop_recursive(3, 12, 4, |inner| {
            prop_oneof![
                prop::collection::vec(inner.clone(), 1..4)
                    .prop_map(|t| json!({"type": "sum", "terms": t})),
                prop::collection::vec(inner, 1..4)
                    .prop_map(|f| json!({"type": "product", "factors": f})),
            ]
        })
        .boxed()
}

fn points(n: usize, d: usize) -> impl Strategy<Value = Points> {
    prop::collection::vec(-2.0f64..2.0, n * d).prop_map(move |v| Points::new(v, d, "x").unwrap())
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn close(a: f64, b: f64, rel: f64, abs: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// K(X, X) of any tree is exactly symmetric, and its smallest eigenvalue is ≥ −1e−10·trace.
    #[test]
    fn gram_matrices_are_symmetric_psd(spec in tree(ALL, D, 2.0), x in points(14, D)) {
        let k = parse_kernel(&spec).unwrap();
        let m = kernel_matrix_symmetric(k.as_ref(), &x);
        let n = x.len();
        for i in 0..n {
            for j in 0..n {
                prop_assert_eq!(m[(i, j)].to_bits(), m[(j, i)].to_bits(), "not symmetric at ({}, {})", i, j);
                prop_assert!(m[(i, j)].is_finite());
            }
        }
        let trace: f64 = (0..n).map(|i| m[(i, i)]).sum();
        let ev = m.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
        prop_assert!(ev[0] >= -1e-10 * trace, "min eigenvalue {:e}, trace {:e}, spec {}", ev[0], trace, spec);
    }

    /// ∂k/∂θ (eval_grad and the batched gram_with_grad) against central differences in θ.
    #[test]
    fn kernel_gradients_match_central_differences(spec in tree(ALL, D, 1.0), x in points(4, D)) {
        let k = parse_kernel(&spec).unwrap();
        let theta = k.theta_vec();
        let nt = theta.len();
        let n = x.len();
        let mut km = faer::Mat::<f64>::zeros(n, n);
        let mut dk = vec![0.0; n * (n + 1) / 2 * nt];
        k.gram_with_grad(&x, &mut km, &mut dk);
        let h = 1e-6;
        let at = |t: &[f64], i: usize, j: usize| {
            let mut kk = k.clone_box();
            kk.set_theta(t);
            kk.eval(x.row(i), x.row(j), i == j)
        };
        let mut g = vec![0.0; nt];
        let mut p = 0;
        for j in 0..n {
            for i in j..n {
                let v = k.eval_grad(x.row(i), x.row(j), i == j, &mut g);
                // the batched path hoists per-leaf work (SE: inverse lengthscales), so it may
                // differ from eval_grad in the last bits
                prop_assert!(close(v, km[(i, j)], 1e-13, 1e-300), "gram_with_grad value at ({}, {}): {:e} vs {:e}", i, j, km[(i, j)], v);
                for t in 0..nt {
                    let (mut tp, mut tm) = (theta.clone(), theta.clone());
                    tp[t] += h;
                    tm[t] -= h;
                    let fd = (at(&tp, i, j) - at(&tm, i, j)) / (2.0 * h);
                    // Central differences are O(h²) accurate; the floor covers their rounding
                    // (≈ ε·|k|/h) for values of order 1.
                    let scale = v.abs().max(1.0);
                    prop_assert!(close(g[t], fd, 1e-5, 1e-8 * scale), "{} d/dθ[{}] at ({}, {}): {:e} vs fd {:e}", spec, t, i, j, g[t], fd);
                    prop_assert!(close(dk[p * nt + t], g[t], 1e-12, 1e-14 * scale), "gram_with_grad gradient");
                }
                p += 1;
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// ∂ log p(y | X, θ)/∂θ (kernel and a learned noise) against central differences.
    #[test]
    fn lml_gradient_matches_central_differences(spec in tree(&["se", "matern12", "matern32", "matern52", "rq", "periodic", "linear", "constant"], 2, 1.0), x in points(10, 2), y in prop::collection::vec(-1.0f64..1.0, 10), ln_noise in -4.0f64..-1.0) {
        let k = parse_kernel(&spec).unwrap();
        let m = GpModel::fit(x, y, k, Mean::Zero, Noise::gaussian(ln_noise.exp()), &FitOptions { optimize: None, ..FitOptions::default() }).unwrap();
        let theta = m.theta();
        let (lml, g) = m.log_marginal_likelihood_at(&theta).unwrap();
        prop_assert!(lml.is_finite());
        let h = 1e-5;
        for t in 0..theta.len() {
            let (mut tp, mut tm) = (theta.clone(), theta.clone());
            tp[t] += h;
            tm[t] -= h;
            let fd = (m.log_marginal_likelihood_at(&tp).unwrap().0 - m.log_marginal_likelihood_at(&tm).unwrap().0) / (2.0 * h);
            prop_assert!(close(g[t], fd, 1e-4, 1e-6 * (1.0 + lml.abs())), "{} dLML/dθ[{}]: {:e} vs fd {:e}", spec, t, g[t], fd);
        }
    }

    /// Kernel specs survive to_spec → JSON text → parse exactly (same spec, bit-identical
    /// Gram matrix), also after moving θ to a random point inside the bounds.
    #[test]
    fn kernel_spec_json_round_trips_exactly(spec in tree(ALL, D, 2.0), x in points(6, D), u in prop::collection::vec(0.0f64..1.0, 64)) {
        let mut k = parse_kernel(&spec).unwrap();
        let b = k.bounds_vec();
        let theta: Vec<f64> = b.iter().zip(&u).map(|((lo, hi), u)| (lo + u * (hi - lo)).clamp(-10.0, 10.0)).collect();
        k.set_theta(&theta);
        let text = serde_json::to_string(&k.to_spec()).unwrap();
        let back = parse_kernel(&serde_json::from_str(&text).unwrap()).unwrap();
        prop_assert_eq!(back.to_spec(), k.to_spec());
        let (a, c) = (kernel_matrix_symmetric(k.as_ref(), &x), kernel_matrix_symmetric(back.as_ref(), &x));
        for i in 0..x.len() {
            for j in 0..x.len() {
                prop_assert_eq!(a[(i, j)].to_bits(), c[(i, j)].to_bits());
            }
        }
    }

    /// A fitted model (briefly optimised) saved as JSON text and loaded again predicts
    /// bit-identical means, variances and covariances.
    #[test]
    fn model_json_round_trips_to_bit_identical_predictions(spec in tree(ALL, 2, 1.0), x in points(12, 2), y in prop::collection::vec(-1.0f64..1.0, 12), xq in points(5, 2), seed in 0u64..1000) {
        let k = parse_kernel(&spec).unwrap();
        let opts = FitOptions { optimize: Some(OptimizeOptions { restarts: 0, max_iter: 6, seed, ..OptimizeOptions::default() }), ..FitOptions::default() };
        let m = GpModel::fit(x, y, k, Mean::Zero, Noise::gaussian(1e-2), &opts).unwrap();
        let text = serde_json::to_string(&m.to_json()).unwrap();
        let back = GpModel::from_json(&serde_json::from_str(&text).unwrap()).unwrap();
        let (p, q) = (m.predict(&xq, true).unwrap(), back.predict(&xq, true).unwrap());
        prop_assert_eq!(bits(&p.mean), bits(&q.mean));
        prop_assert_eq!(bits(&p.variance), bits(&q.variance));
        prop_assert_eq!(bits(p.cov.as_ref().unwrap()), bits(q.cov.as_ref().unwrap()));
        prop_assert_eq!(m.log_marginal_likelihood().to_bits(), back.log_marginal_likelihood().to_bits());
    }
}

/// ∫_{−∞}^{∞} g(ξ) dξ by ξ = c·tan θ and composite Simpson over θ ∈ (−π/2, π/2), all nodes in
/// one call of `g` (a kernel_psd call on every node).
fn integrate_line(g: impl Fn(&[f64]) -> Vec<f64>, c: f64, n: usize) -> f64 {
    let h = PI / n as f64;
    let th: Vec<f64> = (1..n).map(|k| -PI / 2.0 + k as f64 * h).collect();
    let xi: Vec<f64> = th.iter().map(|t| c * t.tan()).collect();
    let v = g(&xi);
    let s: f64 = th
        .iter()
        .zip(&v)
        .enumerate()
        .map(|(k, (t, v))| v * c / (t.cos() * t.cos()) * if k % 2 == 0 { 4.0 } else { 2.0 })
        .sum();
    s * h / 3.0
}

/// A 1-D stationary kernel whose spectrum has a closed form: a sum of terms, each a product
/// of up to two periodic or constant factors and at most one se / Matérn factor (products of
/// two densities over one dimension are convolutions, which kernel_psd refuses). Not
/// matern12: its ξ^{−2} tail leaves the integrand nonzero at θ = ±π/2, where `integrate_line`
/// has no nodes (tests/it/spectra.rs integrates it with the end points).
fn spectral_kernel() -> BoxedStrategy<Value> {
    let density = leaf(&["se", "matern32", "matern52"], 1, 1.0);
    let line = leaf(&["periodic", "constant"], 1, 0.7);
    let term = (prop::option::of(density), prop::collection::vec(line, 0..3)).prop_filter_map(
        "an empty product",
        |(d, mut l)| {
            if let Some(d) = d {
                l.push(d);
            }
            match l.len() {
                0 => None,
                1 => Some(l.pop().unwrap()),
                _ => Some(json!({"type": "product", "factors": l})),
            }
        },
    );
    prop::collection::vec(term, 1..4)
        .prop_map(|t| if t.len() == 1 { t[0].clone() } else { json!({"type": "sum", "terms": t}) })
        .boxed()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// The continuous part of the two-sided spectrum integrates, and the line powers add, to
    /// k(0), which is also the reported variance; the one-sided spectrum over [0, ∞) likewise.
    #[test]
    fn spectra_integrate_to_the_kernel_variance(spec in spectral_kernel()) {
        let k = parse_kernel(&spec).unwrap();
        let k0 = k.eval(&[0.3], &[0.3], false);
        let sp = &spec;
        let psd = |one_sided: bool| move |xi: &[f64]| {
            let f = Points::from_column(xi.iter().map(|x| if one_sided { x.abs() } else { *x }).collect(), "f").unwrap();
            kernel_psd(sp, &f, &KernelPsdOptions { one_sided, dx: None }).unwrap().psd
        };
        let s = kernel_psd(&spec, &Points::from_column(vec![0.0], "f").unwrap(), &KernelPsdOptions { one_sided: false, dx: None }).unwrap();
        prop_assert!(close(s.variance, k0, 1e-12, 0.0), "reported variance {:e} vs k(0) {:e}", s.variance, k0);
        let lines: f64 = s.lines.iter().map(|l| l.power).sum();
        let two = integrate_line(psd(false), 1.0, 8_000);
        prop_assert!(close(two + lines, k0, 1e-6, 1e-12), "{}: ∫S = {:e} + lines {:e} vs k(0) {:e}", spec, two, lines, k0);
        let one = 0.5 * integrate_line(psd(true), 1.0, 8_000);
        prop_assert!(close(one + lines, k0, 1e-6, 1e-12), "{}: one-sided ∫S = {:e} + lines {:e} vs k(0) {:e}", spec, one, lines, k0);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// A cascade whose stage 0 has no uncertainty (prior variance 1e−30 around the mean
    /// m(y) = y, so f̂₀(y) = y with cov ≈ 1e−30) equals a direct fit of the device against the
    /// true values (the reference readings) with the same kernel and σ², in every mode that
    /// has a σ² ("literal" has none: its Σ is the zero matrix plus jitter).
    #[test]
    fn cascade_with_an_exact_upper_stage_equals_a_direct_fit(
        spec in tree(&["se", "matern32", "matern52", "periodic", "linear", "constant"], 2, 1.0),
        x0 in prop::collection::vec(-1.0f64..1.0, 12),
        x1 in points(15, 2),
        r1 in prop::collection::vec(-1.0f64..1.0, 15),
        ln_noise in -6.0f64..-2.0,
        mode in prop::sample::select(&["full", "diagonal", "none"][..]),
        xq in points(6, 2),
    ) {
        let sn2 = ln_noise.exp();
        let y0: Vec<f64> = x0.iter().map(|v| v + 0.1 * (3.0 * v).sin()).collect();
        let noise = json!({"type": "gaussian", "variance": sn2, "fixed": true});
        let req = json!({"propagation": mode, "optimize": false, "stages": [
            {"input": x0, "target": y0, "kernel": {"type": "se", "variance": 1e-30, "lengthscale": 0.3, "bounds": {"variance": [1e-40, 1.0]}}, "noise": {"type": "gaussian", "variance": 1e-8, "fixed": true}},
            {"input": {"data": x1.data(), "dims": 2}, "reference": r1, "kernel": spec, "mean": {"type": "input", "dim": 0}, "noise": noise},
        ]});
        let c = CascadeRequest::from_json(&req).unwrap().fit().unwrap();
        let mut nz = Noise::gaussian(sn2);
        nz.learned.as_mut().unwrap().fixed = true;
        let direct = GpModel::fit(x1, r1.clone(), parse_kernel(&spec).unwrap(), Mean::Input(0), nz, &FitOptions { optimize: None, ..FitOptions::default() }).unwrap();
        let (a, b) = (c.predict(&xq, false).unwrap(), direct.predict(&xq, false).unwrap());
        let scale = r1.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for i in 0..xq.len() {
            prop_assert!(close(a.mean[i], b.mean[i], 1e-9, 1e-12 * scale), "{} mean[{}]: {:e} vs {:e}", mode, i, a.mean[i], b.mean[i]);
            prop_assert!(close(a.latent[i], b.variance[i], 1e-7, 1e-14), "{} variance[{}]: {:e} vs {:e}", mode, i, a.latent[i], b.variance[i]);
        }
    }
}
