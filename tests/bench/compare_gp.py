#!/usr/bin/env python3
"""Runs the GP-fit benchmark natively (cargo bench), in Node/wasm and with scikit-learn, and
prints seconds side by side with the wasm/native and sklearn/native ratios.

Run from the repository root:  python3 tests/bench/compare_gp.py [--sizes 250 500 1000 2000] [--no-sklearn]
(needs pkg/ built by .ci/build-pkg and scikit-learn per tests/fixtures/requirements.txt)
"""
import argparse
import json
import subprocess


def run(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return {r["n"]: r for r in (json.loads(l) for l in out.splitlines() if l.startswith("{"))}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[250, 500, 1000, 2000])
    ap.add_argument("--no-sklearn", action="store_true")
    a = ap.parse_args()
    sizes = [str(s) for s in a.sizes]
    native = run(["cargo", "bench", "--quiet", "--bench", "gp_fit", "--"] + sizes)
    wasm = run(["node", "tests/node/bench_gp.mjs"] + sizes)
    sk = {} if a.no_sklearn else run(["python3", "tests/bench/sklearn_bench.py", "--sizes"] + sizes)
    print(f"{'N':>6} {'native s':>10} {'wasm s':>10} {'sklearn s':>10} {'wasm/native':>12} {'sklearn/native':>15} {'LML native':>12} {'LML sklearn':>12}")
    for n in a.sizes:
        nt, wt = native[n]["seconds"], wasm[n]["seconds"]
        s = sk.get(n)
        st = f"{s['seconds']:10.3f}" if s else f"{'-':>10}"
        sr = f"{s['seconds'] / nt:15.1f}" if s else f"{'-':>15}"
        sl = f"{s['lml']:12.3f}" if s else f"{'-':>12}"
        print(f"{n:>6} {nt:10.3f} {wt:10.3f} {st} {wt / nt:12.2f} {sr} {native[n]['lml']:12.3f} {sl}")


if __name__ == "__main__":
    main()
