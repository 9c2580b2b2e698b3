#!/usr/bin/env python3
"""scikit-learn/numpy reference timing for one run of the thesis §2.5 Monte Carlo (Case 2.1).

Per run, the same fits as cascal's `case2_mc` bench (methods full, none, lookup):
  * eq. 2.38 data (numpy generator; not bit-identical to cascal's, timing only),
  * stage 0 (f̂_{2→3}): GaussianProcessRegressor with ConstantKernel·RBF + WhiteKernel on the
    residual y3 − y2 (mean m(y) = y), n_restarts_optimizer=2,
  * "none" (Alternative 1): the same model on (y1, f̂_{2→3}(y2) − y1), warm-started from stage
    0's kernel, no restarts,
  * "full" (Algorithm 1 + learned σ²): scikit-learn has no full likelihood covariance, so the
    log marginal likelihood of K + cov(f̂_{2→3}(Ȳ2)) + σ²I and its analytic gradient are written
    in numpy and maximised with scipy's L-BFGS-B from the same warm start,
  * "lookup": scipy CubicSpline tables,
  * J (eq. 2.27) on 2000 points for each.
Bounds as cascal's: variance [1e-8, 1], lengthscale [1e-2, 10], σn² [1e-12, 1e-2].

    python3 tests/bench/sklearn_case2.py --runs 50
Prints seconds per run and the median J per method as JSON.
"""
import argparse
import json
import time
import warnings

import numpy as np
import scipy
import sklearn
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

VB, LB, NB = (1e-8, 1.0), (1e-2, 10.0), (1e-12, 1e-2)


def draw(rng):
    while True:
        maps = []
        for _ in range(2):
            a, b = rng.normal(0, 1e-2, 10), rng.normal(0, 1e-2, 10)
            w = rng.normal(0, np.sqrt(6.0), 10)
            maps.append((a, b, w))
        t = np.linspace(0, 1, 2001)
        if all(np.all(np.diff(g(m, t)) > 0) for m in maps):
            return maps


def g(m, y):
    a, b, w = m
    wy = np.outer(y, w)
    return y + np.sin(wy) @ a + np.cos(wy) @ b


def inverse(m, y):
    t = np.interp(y, g(m, np.linspace(0, 1, 4001)), np.linspace(0, 1, 4001))
    for _ in range(4):  # Newton polish
        a, b, w = m
        wt = np.outer(t, w)
        d = 1 + np.cos(wt) @ (a * w) - np.sin(wt) @ (b * w)
        t = np.clip(t - (g(m, t) - y) / d, 0, 1)
    return t


def kernel0():
    return ConstantKernel(1e-3, VB) * RBF(0.3, LB) + WhiteKernel(1e-6, NB)


def full_fit(x, y, cov, theta0):
    """Max LML of N(x, K + cov + σ²I) over log(σf², ℓ, σn²), analytic gradient."""
    d2 = (x[:, None] - x[None, :]) ** 2
    r = y - x

    def nll(th):
        s2, l, n2 = np.exp(th)
        k = s2 * np.exp(-0.5 * d2 / l**2)
        a = k + cov + n2 * np.eye(len(x))
        try:
            c = scipy.linalg.cho_factor(a, lower=True)
        except np.linalg.LinAlgError:
            return 1e25, np.zeros(3)
        al = scipy.linalg.cho_solve(c, r)
        lml = -0.5 * r @ al - np.log(np.diag(c[0])).sum() - 0.5 * len(x) * np.log(2 * np.pi)
        w = np.outer(al, al) - scipy.linalg.cho_solve(c, np.eye(len(x)))
        grads = [k, k * d2 / l**2, n2 * np.eye(len(x))]
        return -lml, -np.array([0.5 * np.sum(w * gk) for gk in grads])

    bounds = [np.log(VB), np.log(LB), np.log(NB)]
    res = minimize(nll, np.clip(theta0, [b[0] for b in bounds], [b[1] for b in bounds]), jac=True, method="L-BFGS-B", bounds=bounds)
    s2, l, n2 = np.exp(res.x)
    k = s2 * np.exp(-0.5 * d2 / l**2)
    a = k + cov + n2 * np.eye(len(x))
    al = np.linalg.solve(a, r)
    return lambda q: q + (s2 * np.exp(-0.5 * (q[:, None] - x[None, :]) ** 2 / l**2)) @ al


def one_run(rng, n1=100):
    (g2, g1) = draw(rng)
    ys2 = np.arange(40) / 39.0
    y2 = g(g2, ys2) + rng.normal(0, 1e-4, 40)
    y3 = ys2 + rng.normal(0, 1e-4, 40)
    ys1 = np.linspace(0, 1, n1)
    d1y1 = g(g1, ys1) + rng.normal(0, 1e-4, n1)
    d1y2 = g(g2, ys1) + rng.normal(0, 1e-4, n1)
    q = np.linspace(g(g1, np.array([0.0]))[0], g(g1, np.array([1.0]))[0], 2000)
    truth = inverse(g1, q)
    out = {}
    gp0 = GaussianProcessRegressor(kernel0(), alpha=0.0, n_restarts_optimizer=2, random_state=0)
    gp0.fit(y2[:, None], y3 - y2)
    mean0, cov0 = gp0.predict(d1y2[:, None], return_cov=True)
    # the latent covariance: remove the white-noise term sklearn adds on the diagonal
    cov0 = cov0 - gp0.kernel_.k2.noise_level * np.eye(n1)
    vt = d1y2 + mean0
    th0 = gp0.kernel_.theta  # log [σf², ℓ, σn²]
    k1 = ConstantKernel(np.exp(th0[0]), VB) * RBF(np.exp(th0[1]), LB) + WhiteKernel(np.exp(th0[2]), NB)
    gp1 = GaussianProcessRegressor(k1, alpha=0.0, n_restarts_optimizer=0)
    gp1.fit(d1y1[:, None], vt - d1y1)
    gp1.kernel_.k2.noise_level = 0.0
    out["none"] = np.sqrt(np.mean((q + gp1.predict(q[:, None]) - truth) ** 2))
    f = full_fit(d1y1, vt, cov0, th0)
    out["full"] = np.sqrt(np.mean((f(q) - truth) ** 2))
    o2, o1 = np.argsort(y2), np.argsort(d1y1)
    t0 = CubicSpline(y2[o2], y3[o2])
    t1 = CubicSpline(d1y1[o1], t0(d1y2[o1]))
    out["lookup"] = np.sqrt(np.mean((t1(q) - truth) ** 2))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    js = {"full": [], "none": [], "lookup": []}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        t = time.perf_counter()
        for _ in range(a.runs):
            for k, v in one_run(rng).items():
                js[k].append(v)
        sec = time.perf_counter() - t
    print(json.dumps({"tool": "sklearn", "case": "2.1", "runs": a.runs, "seconds_per_run": sec / a.runs,
                      "median_J": {k: float(np.median(v)) for k, v in js.items()},
                      "sklearn": sklearn.__version__, "numpy": np.__version__, "scipy": scipy.__version__}))


if __name__ == "__main__":
    main()
