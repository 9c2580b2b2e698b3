#!/usr/bin/env python3
"""scikit-learn/numpy reference timing for stage 1 of the 2-DOF CPA cascade (thesis §4.5.4).

What it measures: wall seconds of ONE axis's stage-1 fit at N1 points, hyperparameter
optimisation included (GaussianProcessRegressor, L-BFGS-B, n_restarts_optimizer=0, the
preset's initial values and bounds), on cascal's own simulation (`simulateCpa({seed, n1})`
from the wasm package, dumped through `node`), so the problem is the one `tests/bench/cpa.rs`
(`speed`) and `tests/node/bench_cpa.mjs` time. The model is cascal's preset
(`cpaPreset({axis, teeth: 4})`, form "product", propagation "none"):
  * stage 0 (not timed into secondsPerAxis, reported separately): residual theodolite − PTB_axis
    on the 25 PTB points, σ0² · Π_{d=z,x} periodic(d; p = 2π, ℓ_d ∈ [0.5, 10]), σ0² ∈ [1e-8, 1],
    white noise ∈ [1e-10, 1e-2]; its predicted true angle at stage1.ptb is the stage-1 target,
  * stage 1 (eq. 4.32, product form): mean m(x) = x_axis, so the residual target − cpa_axis is
    fitted with σ_H² · periodic_H(φ_axis; p = 2π/4, ℓ_H) × periodic_L(φ_z; 2π, ℓ_z) ×
    periodic_L(φ_x; 2π, ℓ_x) + white σ², σ_H² ∈ [1e-8, 0.1], ℓ ∈ [1, 10], σ² ∈ [1e-7, 1e-2],
    starting at σ_H² = 1e-4, ℓ = 1, σ² = 1e-6,
  * periodic(d) = exp(−2 sin²(π (a_d − b_d)/p) / ℓ²) on one column (`PeriodicDim` below, with
    its analytic gradient w.r.t. log ℓ; scikit-learn's ExpSineSquared is isotropic over the
    Euclidean distance, so it cannot express this). The kernel is checked against a direct numpy
    formula and against a central difference of itself before anything is timed.
Also recorded: the reached LML and hyperparameters, the evaluation count and seconds per
LML+gradient evaluation, sklearn's LML at cascal's own fitted hyperparameters (`fitCpa`), the
held-out RMS of the predicted true angle at heldOut.cpa vs heldOut.truth[:, axis], the load
average before and after.

    nice -n 10 python3 tests/bench/sklearn_cpa.py [--n1 6400] [--axis 0] [--pkg pkg] [--out tests/bench/sklearn_cpa.json]

(threads: OMP_NUM_THREADS / OPENBLAS_NUM_THREADS left at the machine default). Written for
scikit-learn 1.9.1, numpy 2.4.6 (scipy-openblas 0.3.31), scipy 1.17.1, Node ≥ 20. Progress
(one line per LML evaluation) goes to stderr, the JSON to --out and stdout.
"""
import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np
import scipy
import sklearn
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Hyperparameter, Kernel, StationaryKernelMixin, NormalizedKernelMixin, WhiteKernel

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
TWO_PI = 2 * np.pi

DUMP_JS = r"""
import { readFileSync, writeFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import { join } from 'node:path';
const [dir, out, seed, n1, axis] = process.argv.slice(2);
const c = await import(pathToFileURL(join(dir, 'cascal.js')).href);
c.initSync({ module: readFileSync(join(dir, 'cascal_bg.wasm')) });
const s = c.simulateCpa({ seed: Number(seed), n1: Number(n1) });
const a = Number(axis);
const P = (p) => ({ dims: p.dims, data: Array.from(p.data) });
const fit = c.fitCpa({ stage0: { input: s.stage0.ptb, target: a ? s.stage0.theodolite.x : s.stage0.theodolite.z },
  stage1: { input: s.stage1.cpa, reference: s.stage1.ptb }, axis: a, propagation: 'none', form: 'product', cvFolds: 0 });
const f = fit.toJSON(), m = fit.predict(s.heldOut.cpa).mean, t = s.heldOut.truth;
f.heldOutRms = Math.sqrt(m.reduce((acc, v, i) => acc + (v - t.data[i * t.dims + a]) ** 2, 0) / m.length);
writeFileSync(out, JSON.stringify({
  preset: c.cpaPreset({ axis: a, teeth: 4 }),
  stage0: { ptb: P(s.stage0.ptb), theodolite: { z: Array.from(s.stage0.theodolite.z), x: Array.from(s.stage0.theodolite.x) } },
  stage1: { cpa: P(s.stage1.cpa), ptb: P(s.stage1.ptb) },
  heldOut: { cpa: P(s.heldOut.cpa), truth: P(s.heldOut.truth) },
  cascal: { stage0: f.stage0, stage1: f.stage1, heldOutRms: f.heldOutRms },
}));
"""


class PeriodicDim(StationaryKernelMixin, NormalizedKernelMixin, Kernel):
    """exp(−2 sin²(π (a_d − b_d)/period) / ℓ²) on column `dim` only; period fixed, ℓ learned."""

    def __init__(self, dim=0, length_scale=1.0, period=TWO_PI, length_scale_bounds=(1e-2, 1e2)):
        self.dim = dim
        self.length_scale = length_scale
        self.period = period
        self.length_scale_bounds = length_scale_bounds

    @property
    def hyperparameter_length_scale(self):
        return Hyperparameter("length_scale", "numeric", self.length_scale_bounds)

    def __call__(self, X, Y=None, eval_gradient=False):
        X = np.atleast_2d(X)
        if Y is None:
            Y = X
        elif eval_gradient:
            raise ValueError("Gradient can only be evaluated when Y is None.")
        s = np.sin((np.pi / self.period) * np.subtract.outer(X[:, self.dim], np.atleast_2d(Y)[:, self.dim]))
        s *= s  # sin²
        s *= 2.0 / self.length_scale**2  # a = 2 sin²/ℓ²
        K = np.exp(-s)
        if not eval_gradient:
            return K
        if self.hyperparameter_length_scale.fixed:
            return K, np.empty((X.shape[0], X.shape[0], 0))
        # ∂K/∂log ℓ = K · 4 sin²/ℓ² = 2 a K
        s *= 2.0
        s *= K
        return K, s[:, :, None]

    def __repr__(self):
        return f"PeriodicDim(dim={self.dim}, length_scale={self.length_scale:.4g}, period={self.period:.6g})"


def periodic_product(spec, n_dims):
    """One cascal periodic leaf → list of PeriodicDim factors (variance handled by the caller)."""
    dims = spec.get("dims", list(range(n_dims)))
    ls = spec["lengthscale"] if isinstance(spec["lengthscale"], list) else [spec["lengthscale"]] * len(dims)
    lb = tuple(spec["bounds"]["lengthscale"])
    return [PeriodicDim(d, float(l), float(spec["period"]), lb) for d, l in zip(dims, ls)]


def build_kernel(spec, noise):
    """cascal kernel spec (periodic leaf or product of periodic leaves) → sklearn kernel."""
    leaves = spec["factors"] if spec["type"] == "product" else [spec]
    var, factors = None, []
    for leaf in leaves:
        assert leaf["type"] == "periodic", leaf
        if "variance" not in leaf.get("fixed", []):
            assert var is None, "one learned variance"
            var = ConstantKernel(float(leaf["variance"]), tuple(leaf["bounds"]["variance"]))
        else:
            assert leaf["variance"] == 1
        factors += periodic_product(leaf, 2)
    k = var
    for f in factors:
        k = k * f
    return k + WhiteKernel(float(noise["variance"]), tuple(noise["bounds"]))


def direct_kernel(X, theta, dims, periods):
    """Direct numpy formula of build_kernel's kernel (without the white term) at exp(theta)."""
    p = np.exp(theta)
    K = np.full((len(X), len(X)), p[0])
    for d, per, l in zip(dims, periods, p[1:]):
        K *= np.exp(-2 * np.sin(np.pi * (X[:, d, None] - X[None, :, d]) / per) ** 2 / l**2)
    return K


def check_kernel(kernel, rng):
    """Max errors of the kernel vs the direct formula and of its gradient vs central differences."""
    X = rng.uniform(0, TWO_PI, (7, 2))
    k = kernel.clone_with_theta(kernel.theta + rng.normal(0, 0.3, kernel.theta.shape))
    K, G = k(X, eval_gradient=True)
    prod = k.k1
    factors = []
    while hasattr(prod, "k1"):
        factors.append(prod.k2)
        prod = prod.k1
    factors = factors[::-1]
    Kd = direct_kernel(X, prod.theta.tolist() + [np.log(f.length_scale) for f in factors], [f.dim for f in factors], [f.period for f in factors])
    Kd += np.exp(k.theta[-1]) * np.eye(len(X))
    val_err = float(np.max(np.abs(K - Kd)) / np.max(np.abs(Kd)))
    h, grad_err = 1e-6, 0.0
    for i in range(len(k.theta)):
        e = np.zeros_like(k.theta)
        e[i] = h
        fd = (k.clone_with_theta(k.theta + e)(X) - k.clone_with_theta(k.theta - e)(X)) / (2 * h)
        grad_err = max(grad_err, float(np.max(np.abs(G[:, :, i] - fd)) / max(np.max(np.abs(fd)), 1e-300)))
    cross = float(np.max(np.abs(k(X, X[:3]) - Kd[:, :3] + np.exp(k.theta[-1]) * np.eye(len(X))[:, :3])))
    return {"valueRelErr": val_err, "gradRelErrVsCentralDiff": grad_err, "crossCovAbsErr": cross}


class TimedGPR(GaussianProcessRegressor):
    """GaussianProcessRegressor that logs each LML(+gradient) evaluation to stderr."""

    def log_marginal_likelihood(self, theta=None, eval_gradient=False, clone_kernel=True):
        t = time.perf_counter()
        r = super().log_marginal_likelihood(theta, eval_gradient, clone_kernel)
        dt = time.perf_counter() - t
        if theta is not None and eval_gradient:
            self.evals_ = getattr(self, "evals_", []) + [dt]
            print(f"  eval {len(self.evals_)}: {dt:.2f} s, LML {r[0]:.6g}, θ = {np.exp(theta)}", file=sys.stderr, flush=True)
        return r


def pts(p):
    return np.asarray(p["data"], float).reshape(-1, p["dims"])


def load_sim(pkg, seed, n1, axis):
    with tempfile.TemporaryDirectory() as d:
        js, out = os.path.join(d, "dump.mjs"), os.path.join(d, "sim.json")
        open(js, "w").write(DUMP_JS)
        subprocess.run(["node", js, os.path.abspath(pkg), out, str(seed), str(n1), str(axis)], check=True)
        return json.load(open(out))


def hyper(k):
    """Learned hyperparameters by readable name: variance, lengthscale(dim, period), noise."""
    prm, out = k.get_params(), {}
    for h, v in zip(k.hyperparameters, np.exp(k.theta)):
        if h.name.endswith("length_scale"):
            f = prm[h.name[: -len("__length_scale")]]
            out[f"lengthscale(dim {f.dim}, period {f.period:.6g})"] = float(v)
        else:
            out[{"constant_value": "variance", "noise_level": "noiseVariance"}[h.name.split("__")[-1]]] = float(v)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n1", type=int, default=6400)
    ap.add_argument("--axis", type=int, default=0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pkg", default=os.path.join(ROOT, "pkg"), help="wasm-pack output directory with cascal.js")
    ap.add_argument("--out", default=os.path.join(ROOT, "tests", "bench", "sklearn_cpa.json"))
    a = ap.parse_args()
    load0 = os.getloadavg()
    sim = load_sim(a.pkg, a.seed, a.n1, a.axis)
    st = sim["preset"]["stages"]
    ax = a.axis
    rng = np.random.default_rng(0)

    # stage 0: residual theodolite − PTB_axis on the PTB points
    x0 = pts(sim["stage0"]["ptb"])
    y0 = np.asarray(sim["stage0"]["theodolite"]["zx"[ax]]) - x0[:, ax]
    k0 = build_kernel(st[0]["kernel"], st[0]["noise"])
    k1 = build_kernel(st[1]["kernel"], st[1]["noise"])
    checks = {"stage0Kernel": check_kernel(k0, rng), "stage1Kernel": check_kernel(k1, rng)}
    print("kernel checks (max relative errors):", json.dumps(checks), file=sys.stderr)
    assert all(v < 1e-6 for c in checks.values() for v in c.values()), checks

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        t = time.perf_counter()
        gp0 = GaussianProcessRegressor(k0, alpha=0.0, optimizer="fmin_l_bfgs_b", n_restarts_optimizer=0, normalize_y=False)
        gp0.fit(x0, y0)
        ptb1, cpa1 = pts(sim["stage1"]["ptb"]), pts(sim["stage1"]["cpa"])
        target = ptb1[:, ax] + gp0.predict(ptb1)
        stage0_s = time.perf_counter() - t
        print(f"stage 0: {stage0_s:.2f} s, {gp0.kernel_}", file=sys.stderr)
        print(f"stage 1: N1 = {len(cpa1)}, {k1}", file=sys.stderr, flush=True)

        # stage 1, timed
        gp1 = TimedGPR(k1, alpha=0.0, optimizer="fmin_l_bfgs_b", n_restarts_optimizer=0, normalize_y=False)
        t = time.perf_counter()
        gp1.fit(cpa1, target - cpa1[:, ax])
        seconds = time.perf_counter() - t
    load1 = os.getloadavg()
    print(f"stage 1 fit: {seconds:.1f} s, {len(gp1.evals_)} evaluations, {gp1.kernel_}", file=sys.stderr, flush=True)

    # held-out RMS of the predicted true angle
    hc, ht = pts(sim["heldOut"]["cpa"]), pts(sim["heldOut"]["truth"])
    pred = np.concatenate([hc[i:i + 2000, ax] + gp1.predict(hc[i:i + 2000]) for i in range(0, len(hc), 2000)])
    rms = float(np.sqrt(np.mean((pred - ht[:, ax]) ** 2)))

    # sklearn's LML at cascal's own stage-1 hyperparameters (on sklearn's stage-0 targets)
    c1 = sim["cascal"]["stage1"]
    kc = build_kernel(c1["kernel"], {"variance": c1["noiseVariance"], "bounds": st[1]["noise"]["bounds"]})
    lml_at_cascal = float(gp1.log_marginal_likelihood(kc.theta))

    threads = os.environ.get("OMP_NUM_THREADS") or os.environ.get("OPENBLAS_NUM_THREADS") or f"default ({os.cpu_count()} cores)"
    res = {
        "tool": f"scikit-learn {sklearn.__version__}, numpy {np.__version__}, scipy {scipy.__version__}, OMP threads {threads}",
        "n1": len(cpa1),
        "axis": ax,
        "seed": a.seed,
        "secondsPerAxis": seconds,
        "what": "stage-1 fit of one axis incl. L-BFGS-B hyperparameter optimisation (GaussianProcessRegressor, n_restarts_optimizer=0), cascal preset product kernel, propagation none",
        "evaluations": len(gp1.evals_),
        "secondsPerEvaluation": {"median": float(np.median(gp1.evals_)), "min": float(np.min(gp1.evals_)), "max": float(np.max(gp1.evals_))},
        "logMarginalLikelihood": float(gp1.log_marginal_likelihood_value_),
        "hyperparameters": hyper(gp1.kernel_),
        "kernel": str(gp1.kernel_),
        "heldOutRms": rms,
        "stage0": {"seconds": stage0_s, "logMarginalLikelihood": float(gp0.log_marginal_likelihood_value_), "hyperparameters": hyper(gp0.kernel_)},
        "cascal": {"stage1LogMarginalLikelihood": c1["logMarginalLikelihood"], "stage0LogMarginalLikelihood": sim["cascal"]["stage0"]["logMarginalLikelihood"],
                   "stage1Hyperparameters": hyper(kc), "sklearnLmlAtCascalHyperparameters": lml_at_cascal,
                   "heldOutRms": sim["cascal"]["heldOutRms"]},
        "kernelChecks": checks,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(), "nice": os.nice(0),
                    "loadavgBefore": load0, "loadavgAfter": load1},
        "command": (f"nice -n {os.nice(0)} " if os.nice(0) else "") + "python3 " + " ".join(sys.argv),
    }
    text = json.dumps(res, indent=1)
    open(a.out, "w").write(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
