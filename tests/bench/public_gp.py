#!/usr/bin/env python3
"""cascal against scikit-learn on public data sets with published GP analyses.

Both data sets ship inside statsmodels (no network at run time):

  co2       Mauna Loa CO2 (statsmodels.datasets.co2, weekly 1958-2001), averaged per calendar
            month as scikit-learn's "GPR on Mauna Loa CO2" example does (N = 521); x in
            decimal years. Kernel of Rasmussen & Williams, GPML section 5.4.3, with the
            example's starting values: long-term SE + SE x periodic (period fixed at 1 year)
            + rational quadratic + short SE + white noise.
  sunspots  yearly sunspot numbers 1700-2008 (statsmodels.datasets.sunspots, N = 309); the
            quasi-periodic form SE x periodic (period free around the 11-year Schwabe cycle)
            + Matern 3/2 + white noise.

Each kernel is written once, as a cascal kernel spec (crate/kernels: every leaf has its own
variance, so scikit-learn gets ConstantKernel(variance) * leaf); the scikit-learn kernel is
built from that spec, so both tools start from the same theta0 inside the same bounds. The
gaussian noise of cascal is scikit-learn's WhiteKernel. Targets are centred the same way for
both: scikit-learn fits y - mean(y) with normalize_y=False, cascal fits y with the constant
mean mean(y); both report log p(y | X, theta) of those residuals, checked below by
evaluating each tool at theta0 without optimising and scikit-learn at cascal's optimum.

Runs: scikit-learn n_restarts_optimizer=10 (11 starts: theta0 and 10 log-uniform draws in
the bounds, random_state=0); cascal restarts 4 (5 starts of the same kind, seed 0) through
the release CLI (native) and through pkg/cascal.node.js (Node/wasm,
tests/bench/public_gp.mjs). Wall time is measured around each whole fit.

Run from the repository root:

    pip install -r tests/bench/requirements-public.txt
    cargo build --release                  # target/release/cascal (or set --cli)
    python3 tests/bench/public_gp.py [--datasets co2 sunspots] [--no-wasm] [--json out.json]

Floor: cascal with 4 restarts reaches an LML >= scikit-learn's best over 10 restarts - 0.1
on every problem, in less wall time than scikit-learn's 10 restarts (native).

`--cascal-restarts` takes a list, e.g. `--cascal-restarts 4 auto`: "auto" is passed to
cascal verbatim as optimize.restarts, for a cascal whose optimiser picks the number of
restarts itself; a cascal that does not accept it reports the error in that row.

Restart cost: the floor "a restart costs <= 2x the evaluations of the initial start
(median)". The table's column takes the median of the 4 restarts of the run above, a sample
of 4 that moves by a factor 1.5 from one seed to the next. `--cost-restarts N --cost-seeds K`
also runs cascal native with N restarts at each seed 0 .. K-1 and reports the median over
all K x N restarts against the initial start's evaluations (the same at every seed), with
the quartiles and how many restarts reached the best optimum; no scikit-learn run, no
wall times (evaluation counts do not depend on threads or load). `--cost-anchor` adds the
anchor: scikit-learn's optimiser (scipy L-BFGS-B on scikit-learn's LML, as in its fit) from
each of the very points cascal started from, its theta mapped through the kernel spec and
checked by scikit-learn's LML at cascal's end points; the same statistics for both, and for
each the restarts that ended within 100 nats of the best optimum (the others collapsed onto a
trivial one: on sunspots white noise or a flat periodic factor, ~300 nats below).
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np
import scipy.optimize
import sklearn
import statsmodels
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process import kernels as K

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
WIDE = [1e-5, 1e5]  # scikit-learn's default bounds, in natural units


def leaf(kind, fixed=(), bounds=None, **params):
    """A cascal leaf spec with explicit bounds on every hyperparameter (default WIDE)."""
    b = {name: list((bounds or {}).get(name, WIDE)) for name in params}
    spec = {"type": kind, **params, "bounds": b}
    if fixed:
        spec["fixed"] = list(fixed)
    return spec


def load_co2():
    from statsmodels.datasets import co2

    s = co2.load_pandas().data["co2"].resample("MS").mean().dropna()
    x = np.array([d.year + (d.month - 1) / 12.0 for d in s.index])
    return x, s.to_numpy(dtype=float)


def load_sunspots():
    from statsmodels.datasets import sunspots

    d = sunspots.load_pandas().data
    return d["YEAR"].to_numpy(dtype=float), d["SUNACTIVITY"].to_numpy(dtype=float)


# Starting values of scikit-learn's Mauna Loa example (GPML section 5.4.3's structure).
CO2_KERNEL = {"type": "sum", "terms": [
    leaf("se", variance=50.0**2, lengthscale=50.0),
    {"type": "product", "factors": [
        leaf("se", variance=2.0**2, lengthscale=100.0),
        leaf("periodic", fixed=["variance", "period"], variance=1.0, lengthscale=1.0, period=1.0),
    ]},
    leaf("rq", variance=0.5**2, lengthscale=1.0, alpha=1.0),
    leaf("se", variance=0.1**2, lengthscale=0.1),
]}
CO2_NOISE = {"type": "gaussian", "variance": 0.1**2, "bounds": WIDE}

# Quasi-periodic sunspot model: cycle amplitude and shape drift (SE envelope, years), the
# ~11-year cycle (period bounded to 5-20 years so it stays the Schwabe cycle), a rough
# Matern 3/2 residual; starting variances of the order of the data's (std ~ 40).
SUN_KERNEL = {"type": "sum", "terms": [
    {"type": "product", "factors": [
        leaf("se", variance=40.0**2, lengthscale=50.0),
        leaf("periodic", fixed=["variance"], bounds={"period": [5.0, 20.0]},
             variance=1.0, lengthscale=1.0, period=11.0),
    ]},
    leaf("matern32", variance=10.0**2, lengthscale=2.0),
]}
SUN_NOISE = {"type": "gaussian", "variance": 10.0**2, "bounds": WIDE}

DATASETS = {
    "co2": (load_co2, CO2_KERNEL, CO2_NOISE,
            "SE + SE*periodic(p=1 fixed) + RQ + SE + white (11 free)"),
    "sunspots": (load_sunspots, SUN_KERNEL, SUN_NOISE,
                 "SE*periodic(p free) + Matern32 + white (7 free)"),
}


def _hp(spec, name):
    """(value, bounds) of one hyperparameter for scikit-learn: "fixed" when cascal fixes it."""
    v = spec[name]
    if name in spec.get("fixed", []):
        return v, "fixed"
    return v, tuple(spec.get("bounds", {}).get(name, WIDE))


def to_sklearn(spec):
    """The scikit-learn kernel equal to a cascal kernel spec (values, bounds, fixed)."""
    t = spec["type"]
    if t == "sum":
        out = to_sklearn(spec["terms"][0])
        for s in spec["terms"][1:]:
            out = out + to_sklearn(s)
        return out
    if t == "product":
        out = to_sklearn(spec["factors"][0])
        for s in spec["factors"][1:]:
            out = out * to_sklearn(s)
        return out
    var, vb = _hp(spec, "variance")
    c = K.ConstantKernel(var, vb)
    ls, lb = _hp(spec, "lengthscale")
    if t == "se":
        return c * K.RBF(ls, lb)
    if t == "matern32":
        return c * K.Matern(ls, lb, nu=1.5)
    if t == "matern52":
        return c * K.Matern(ls, lb, nu=2.5)
    if t == "matern12":
        return c * K.Matern(ls, lb, nu=0.5)
    if t == "rq":
        a, ab = _hp(spec, "alpha")
        return c * K.RationalQuadratic(ls, a, lb, ab)
    if t == "periodic":
        # cascal: sigma^2 exp(-2 sin^2(pi tau / p) / l^2), crate/kernels/periodic.rs: exactly
        # ExpSineSquared(length_scale=l, periodicity=p).
        p, pb = _hp(spec, "period")
        return c * K.ExpSineSquared(ls, p, lb, pb)
    raise ValueError(f"no scikit-learn equivalent for kernel type {t}")


def sklearn_kernel(kernel, noise):
    nb = "fixed" if noise.get("fixed") else tuple(noise.get("bounds", WIDE))
    return to_sklearn(kernel) + K.WhiteKernel(noise["variance"], nb)


def sklearn_fit(x, yc, kernel, noise, restarts):
    """scikit-learn's fit with its default optimiser, each start recorded: the callable makes
    the same scipy call as optimizer="fmin_l_bfgs_b" (L-BFGS-B, jac=True, scipy's default
    options), and scikit-learn draws the restarts itself as it does for the default."""
    starts = []

    def lbfgsb(obj_func, initial_theta, bounds):
        r = scipy.optimize.minimize(obj_func, initial_theta, method="L-BFGS-B", jac=True,
                                    bounds=bounds)
        starts.append({"lml": -float(r.fun), "evaluations": int(r.nfev),
                       "iterations": int(r.nit), "converged": bool(r.success)})
        return r.x, r.fun

    gp = GaussianProcessRegressor(sklearn_kernel(kernel, noise), alpha=1e-10,
                                  optimizer=lbfgsb, n_restarts_optimizer=restarts,
                                  normalize_y=False, random_state=0)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        t0 = time.perf_counter()
        gp.fit(x[:, None], yc)
        sec = time.perf_counter() - t0
    return gp, sec, len(w), starts


# cascal's order of a leaf's hyperparameters in theta (crate/kernels/<leaf>.rs); scikit-learn
# orders each kernel's by name, so theta vectors are mapped through the specs, not by position.
LEAF_ORDER = {"rq": ["variance", "lengthscale", "alpha"],
              "periodic": ["variance", "lengthscale", "period"]}


def with_theta(kernel, noise, theta):
    """(kernel spec, noise spec) with the free hyperparameters set from a cascal theta (log
    space, leaves depth first, then the noise variance)."""
    rest = list(theta)

    def walk(spec):
        spec = dict(spec)
        if spec["type"] in ("sum", "product"):
            part = "terms" if spec["type"] == "sum" else "factors"
            spec[part] = [walk(s) for s in spec[part]]
            return spec
        for name in LEAF_ORDER.get(spec["type"], ["variance", "lengthscale"]):
            if name not in spec.get("fixed", []):
                spec[name] = math.exp(rest.pop(0))
        return spec

    k = walk(kernel)
    n = dict(noise)
    if not n.get("fixed"):
        n["variance"] = math.exp(rest.pop(0))
    assert not rest, "theta longer than the spec's free hyperparameters"
    return k, n


def anchor_starts(x, yc, kernel, noise, starts):
    """scikit-learn's optimiser (scipy L-BFGS-B on its LML, as in sklearn_fit) from each of
    cascal's starting points: per start the evaluations and the LML reached, and the largest
    relative difference between scikit-learn's LML at cascal's end points and cascal's own
    (a check of the theta mapping)."""
    gp = GaussianProcessRegressor(sklearn_kernel(kernel, noise), alpha=1e-10, optimizer=None,
                                  normalize_y=False).fit(x[:, None], yc)
    bounds = gp.kernel_.bounds

    def neg_lml(t):
        v, g = gp.log_marginal_likelihood(t, eval_gradient=True, clone_kernel=False)
        return -v, -g

    out, mismatch = [], 0.0
    for s in starts:
        end = sklearn_kernel(*with_theta(kernel, noise, s["theta"])).theta
        mismatch = max(mismatch, abs(-neg_lml(end)[0] - s["lml"]) / max(abs(s["lml"]), 1.0))
        t0 = np.clip(sklearn_kernel(*with_theta(kernel, noise, s["start"])).theta,
                     bounds[:, 0], bounds[:, 1])
        r = scipy.optimize.minimize(neg_lml, t0, method="L-BFGS-B", jac=True, bounds=bounds)
        out.append({"lml": -float(r.fun), "evaluations": int(r.nfev)})
    return out, mismatch


def sklearn_lml_at(x, yc, kernel, noise):
    """scikit-learn's LML with the hyperparameters kept (no optimisation)."""
    gp = GaussianProcessRegressor(sklearn_kernel(kernel, noise), alpha=1e-10, optimizer=None,
                                  normalize_y=False).fit(x[:, None], yc)
    return gp.log_marginal_likelihood_value_


def write_csv(directory, name, x, y):
    """The data set as the CSV `cascal fit` reads (columns x, y, full precision); its path."""
    csv = os.path.join(directory, f"{name}.csv")
    with open(csv, "w") as f:
        f.write("x,y\n")
        for xi, yi in zip(x, y):
            f.write(f"{float(xi)!r},{float(yi)!r}\n")
    return csv


def cascal_native(cli, csv, kernel, noise, mean, restarts, optimize=True, seed=0):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "model.json")
        cmd = [cli, "fit", csv, "--x", "x", "--y", "y", "--kernel", json.dumps(kernel),
               "--noise", json.dumps(noise), "--mean", json.dumps(mean), "--engine", "dense",
               "-o", out]
        cmd += ["--restarts", str(restarts), "--seed", str(seed)] if optimize else ["--no-optimize"]
        t0 = time.perf_counter()
        r = subprocess.run(cmd, capture_output=True, text=True)
        sec = time.perf_counter() - t0
        if r.returncode != 0:
            lines = (r.stderr or r.stdout).strip().splitlines()
            return {"error": next((l for l in lines if "error" in l), lines[0]).strip()}
        with open(out) as f:
            model = json.load(f)
    return {"lml": model["fit"]["logMarginalLikelihood"], "seconds": sec, "model": model}


def cascal_wasm(req_path, restarts):
    r = subprocess.run(["node", os.path.join(ROOT, "tests/bench/public_gp.mjs"), req_path,
                        json.dumps(restarts)], capture_output=True, text=True)
    if r.returncode != 0:
        return {"error": (r.stderr or r.stdout).strip().splitlines()[-1]}
    return json.loads(r.stdout.strip().splitlines()[-1])


def fitted_parts(model):
    """(kernel spec, noise spec) of a cascal model file with the fitted values."""
    noise = model["noise"]
    var = noise.get("variance")
    return model["kernel"], {"type": "gaussian", "variance": var, "bounds": WIDE}


def starts_summary(report):
    """Per start: LML reached and likelihood evaluations (from the optimiser report)."""
    if not report:
        return None
    return [{"lml": s["value"], "start": s["start"], "theta": s["theta"],
             "evaluations": s["evaluations"], "iterations": s["iterations"],
             "failed": s["failedEvaluations"], "termination": s["termination"],
             "projected_gradient": s.get("projectedGradient")}
            for s in report["starts"]]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--datasets", nargs="+", default=list(DATASETS), choices=list(DATASETS))
    ap.add_argument("--sklearn-restarts", type=int, default=10)
    ap.add_argument("--cascal-restarts", nargs="+", default=["4"],
                    help='restart counts for cascal; "auto" is passed through verbatim')
    ap.add_argument("--cli", default=os.path.join(
        os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")), "release", "cascal"))
    ap.add_argument("--no-wasm", action="store_true")
    ap.add_argument("--json", help="also write every measurement here")
    ap.add_argument("--cost-restarts", type=int, default=0,
                    help="restart cost over many restarts: this many restarts per seed")
    ap.add_argument("--cost-seeds", type=int, default=5, help="seeds 0 .. K-1 of that run")
    ap.add_argument("--cost-anchor", action="store_true",
                    help="also run scikit-learn's optimiser from each of cascal's starts")
    ap.add_argument("--cost-only", action="store_true",
                    help="only the restart-cost run (no scikit-learn, no wasm)")
    a = ap.parse_args()

    print(f"scikit-learn {sklearn.__version__}, numpy {np.__version__}, statsmodels "
          f"{statsmodels.__version__}, python {sys.version.split()[0]}, cli {a.cli}")
    if a.cost_only:
        a.cost_restarts = a.cost_restarts or 20
        restart_costs(a)
        return
    rows, records = [], []
    for name in a.datasets:
        load, kernel, noise, label = DATASETS[name]
        x, y = load()
        ym = float(y.mean())
        yc = y - ym
        mean = {"type": "constant", "value": ym}
        with tempfile.TemporaryDirectory() as d:
            csv = write_csv(d, name, x, y)
            req = os.path.join(d, f"{name}.json")
            with open(req, "w") as f:
                json.dump({"x": x.tolist(), "y": y.tolist(), "kernel": kernel, "noise": noise,
                           "mean": mean, "engine": "dense"}, f)

            # Same LML convention: both tools at theta0, nothing optimised.
            sk0 = sklearn_lml_at(x, yc, kernel, noise)
            cn0 = cascal_native(a.cli, csv, kernel, noise, mean, 0, optimize=False)
            gp, sk_sec, sk_warn, sk_starts = sklearn_fit(x, yc, kernel, noise,
                                                         a.sklearn_restarts)
            sk_lml = gp.log_marginal_likelihood_value_
            print(f"\n{name}: N = {len(x)}, {label}\n  LML at theta0: sklearn {sk0:.4f}, "
                  f"cascal {cn0.get('lml', cn0.get('error'))}\n  sklearn {a.sklearn_restarts} "
                  f"restarts: LML {sk_lml:.4f} in {sk_sec:.2f} s ({sk_warn} warnings)\n"
                  f"    kernel {gp.kernel_}")
            for i, st in enumerate(sk_starts):
                print(f"    start {i}: LML {st['lml']}, {st['evaluations']} evaluations, "
                      f"{st['iterations']} iterations, converged {st['converged']}")
            for rs in a.cascal_restarts:
                rv = rs if rs == "auto" else int(rs)
                cn = cascal_native(a.cli, csv, kernel, noise, mean, rv)
                cw = {"skipped": True} if a.no_wasm else cascal_wasm(req, rv)
                rec = {"dataset": name, "n": len(x), "kernel": label,
                       "sklearn_restarts": a.sklearn_restarts, "sklearn_lml": sk_lml,
                       "sklearn_seconds": sk_sec, "sklearn_lml_theta0": sk0,
                       "sklearn_starts": sk_starts,
                       "cascal_lml_theta0": cn0.get("lml"), "cascal_restarts": rs,
                       "native": {k: v for k, v in cn.items() if k != "model"},
                       "wasm": {k: v for k, v in cw.items() if k != "starts"}}
                if "model" in cn:
                    kf, nf = fitted_parts(cn["model"])
                    rec["sklearn_lml_at_cascal_optimum"] = sklearn_lml_at(x, yc, kf, nf)
                    rec["native"]["starts"] = starts_summary(cn["model"].get("fit", {})
                                                             .get("optimizer"))
                    rec["native"]["kernel"] = kf
                    rec["native"]["noise_variance"] = nf["variance"]
                    print(f"  cascal native restarts {rs}: LML {cn['lml']:.4f} in "
                          f"{cn['seconds']:.2f} s (scikit-learn's LML there: "
                          f"{rec['sklearn_lml_at_cascal_optimum']:.4f})")
                    for i, s in enumerate(rec["native"]["starts"] or []):
                        print(f"    start {i}: LML {s['lml']}, {s['evaluations']} evaluations,"
                              f" {s['iterations']} iterations, {s['failed']} failed, "
                              f"|grad| {s['projected_gradient']}, {s['termination']}")
                else:
                    print(f"  cascal native restarts {rs}: {cn['error']}")
                if "starts" in cw:
                    rec["wasm"]["starts"] = cw["starts"]
                if "lml" in cw:
                    print(f"  cascal wasm restarts {rs}: LML {cw['lml']:.4f} in "
                          f"{cw['seconds']:.2f} s")
                elif "error" in cw:
                    print(f"  cascal wasm restarts {rs}: {cw['error']}")
                records.append(rec)

    print(f"\n| data set | N | kernel | sklearn best LML ({a.sklearn_restarts} restarts) | sklearn s | cascal "
          "restarts | native LML | native s | wasm LML | wasm s | native − sklearn LML | "
          "restart evaluations / initial start's (median) | floor |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    all_ok = True
    for r in records:
        n, w = r["native"], r["wasm"]
        nl = n.get("lml")
        wl = w.get("lml")
        diff = nl - r["sklearn_lml"] if nl is not None else None
        ok = (nl is not None and diff >= -0.1 and n["seconds"] < r["sklearn_seconds"])
        if r["cascal_restarts"] == "4":
            all_ok &= ok
        r["floor"] = ok
        verdict = "met" if ok else ("not run (cascal refused the option)" if "error" in n
                                    else "missed")
        f = lambda v, p: "–" if v is None else f"{v:.{p}f}"
        # the floor "a restart costs <= 2x the evaluations of the initial start (median)"
        st = n.get("starts") or []
        cost = (float(np.median([s["evaluations"] for s in st[1:]])) / st[0]["evaluations"]
                if len(st) > 1 and st[0]["evaluations"] else None)
        r["restart_cost"] = cost
        print(f"| {r['dataset']} | {r['n']} | {r['kernel']} | {r['sklearn_lml']:.3f} | "
              f"{r['sklearn_seconds']:.2f} | {r['cascal_restarts']} | {f(nl, 3)} | "
              f"{f(n.get('seconds'), 2)} | {f(wl, 3)} | {f(w.get('seconds'), 2)} | "
              f"{f(diff, 3)} | {f(cost, 2)} | {verdict} |")
    print(f"\nfloor (restarts 4: LML >= sklearn best - 0.1 and native faster than sklearn): "
          f"{'met on every problem' if all_ok else 'MISSED'}")
    costs = restart_costs(a) if a.cost_restarts else []
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"sklearn": sklearn.__version__, "numpy": np.__version__,
                       "statsmodels": statsmodels.__version__, "records": records,
                       "restart_costs": costs}, f, indent=1)


# A restart that ends this far below the best optimum has collapsed onto a trivial one (on
# sunspots ~300 nats below: white noise, or the periodic factor flat; on co2 a term lost).
COLLAPSED_NATS = 100.0


def cost_summary(runs, best):
    """The restart-cost statistics of one tool: runs = per seed, its starts (initial first),
    each {"lml", "evaluations"}; best = the best LML either tool reached."""
    first = {st[0]["evaluations"] for st in runs}
    evals = [s["evaluations"] for st in runs for s in st[1:]]
    ends = [s["lml"] for st in runs for s in st[1:]]
    if not evals or len(first) != 1:
        return None
    e0 = first.pop()
    kept = [e for e, v in zip(evals, ends) if v is not None and v >= best - COLLAPSED_NATS]
    per_seed = [float(np.median([s["evaluations"] for s in st[1:]])) for st in runs]
    return {"initial_evaluations": e0, "restart_evaluations": evals,
            "median": float(np.median(evals)), "quartiles": np.percentile(evals, [25, 75]).tolist(),
            "ratio": float(np.median(evals)) / e0,
            "per_seed": [min(per_seed) / e0, max(per_seed) / e0],
            "at_best": sum(1 for v in ends if v is not None and v >= best - 0.1),
            "not_collapsed": len(kept),
            "median_not_collapsed": float(np.median(kept)) if kept else None}


def restart_costs(a):
    """The restart-cost floor over `cost_seeds` x `cost_restarts` restarts per data set; with
    `cost_anchor` also scikit-learn's optimiser from the same starting points."""
    out = []
    print(f"\nrestart cost over {a.cost_seeds} seeds x {a.cost_restarts} restarts (native"
          f"{'; scikit-learn L-BFGS-B from the same starts' if a.cost_anchor else ''}):")
    print(f"| data set | optimiser | initial start's evaluations | restarts | median restart "
          f"evaluations (quartiles) | median / initial | median per seed | at the best "
          f"optimum | ending within {COLLAPSED_NATS:.0f} nats of it: count, median evaluations "
          f"| floor |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name in a.datasets:
        load, kernel, noise, _ = DATASETS[name]
        x, y = load()
        mean = {"type": "constant", "value": float(y.mean())}
        runs, anchor, mismatch = [], [], 0.0
        with tempfile.TemporaryDirectory() as d:
            csv = write_csv(d, name, x, y)
            for seed in range(a.cost_seeds):
                cn = cascal_native(a.cli, csv, kernel, noise, mean, a.cost_restarts, seed=seed)
                if "model" not in cn:
                    print(f"  {name} seed {seed}: {cn.get('error')}")
                    continue
                runs.append(starts_summary(cn["model"]["fit"]["optimizer"]))
        if a.cost_anchor:
            for st in runs:
                done, m = anchor_starts(x, y - y.mean(), kernel, noise, st)
                anchor.append(done)
                mismatch = max(mismatch, m)
        ends = [s["lml"] for st in runs + anchor for s in st if s["lml"] is not None]
        best = max(ends, default=-math.inf)
        rec = {"dataset": name, "best_lml": best}
        for tool, tool_runs in (("cascal", runs), ("scikit-learn", anchor)):
            c = cost_summary(tool_runs, best) if tool_runs else None
            if c is None:
                if tool == "cascal":
                    print(f"| {name} | cascal | – | – | – | – | – | – | – | not measured |")
                continue
            rec[tool] = c
            floor = ("met" if c["ratio"] <= 2 else "missed") if tool == "cascal" else "–"
            mc = c["median_not_collapsed"]
            print(f"| {name} | {tool} | {c['initial_evaluations']} | "
                  f"{len(c['restart_evaluations'])} | {c['median']:.1f} "
                  f"({c['quartiles'][0]:.1f}–{c['quartiles'][1]:.1f}) | {c['ratio']:.2f} | "
                  f"{c['per_seed'][0]:.2f}–{c['per_seed'][1]:.2f} | {c['at_best']} | "
                  f"{c['not_collapsed']}, {'–' if mc is None else f'{mc:.1f}'} | {floor} |")
        if a.cost_anchor:
            rec["theta_mapping_mismatch"] = mismatch
            print(f"  ({name}: scikit-learn's LML at cascal's end points matches cascal's to "
                  f"{mismatch:.1e} relative, the check of the theta mapping)")
        out.append(rec)
    return out


if __name__ == "__main__":
    main()
