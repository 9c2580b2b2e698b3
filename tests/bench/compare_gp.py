#!/usr/bin/env python3
"""Runs the GP-fit benchmark natively (cargo bench), in Node/wasm (1 and more threads) and with
scikit-learn, and prints seconds side by side with the ratios against scikit-learn, measured in
the same round; with --repeats R it runs R rounds and ends with each ratio's range.

Run from the repository root:
  python3 tests/bench/compare_gp.py [--sizes 250 500 1000 2000] [--threads 1 2] [--repeats 3] [--no-sklearn]
(needs pkg/ built by .ci/build-pkg and scikit-learn per tests/fixtures/requirements.txt)
"""
import argparse
import json
import os
import platform
import subprocess


def run(cmd, key=("n",)):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return {tuple(r[k] for k in key): r for r in (json.loads(l) for l in out.splitlines() if l.startswith("{"))}


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "?"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[250, 500, 1000, 2000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, os.cpu_count() or 1])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--no-sklearn", action="store_true")
    a = ap.parse_args()
    sizes = [str(s) for s in a.sizes]
    threads = sorted(set(a.threads))
    print(f"machine: {cpu_model()}, {os.cpu_count()} logical CPUs; native and "
          f"wasm: Node {subprocess.run(['node', '--version'], capture_output=True, text=True).stdout.strip()}, "
          f"threads {threads}; sklearn: BLAS threads as threadpoolctl reports")
    ratios = {}
    for rep in range(a.repeats):
        native = run(["cargo", "bench", "--quiet", "--bench", "gp_fit", "--"] + sizes
                     + ["--threads", ",".join(map(str, threads))], key=("n", "threads"))
        wasm = run(["node", "tests/node/bench_gp.mjs"] + sizes + ["--threads", ",".join(map(str, threads))],
                   key=("n", "threads"))
        sk = {} if a.no_sklearn else run(["python3", "tests/bench/sklearn_bench.py", "--sizes"] + sizes)
        if sk and rep == 0:
            s0 = next(iter(sk.values()))
            print(f"sklearn {s0.get('sklearn')}, threads {s0.get('threads')}")
        print(f"round {rep + 1}")
        head = f"{'N':>6}"
        for t in threads:
            head += f" {'native×' + str(t) + ' s':>11}"
        for t in threads:
            head += f" {'wasm×' + str(t) + ' s':>10}"
        head += f" {'sklearn s':>10}"
        for t in threads:
            head += f" {'sk/native×' + str(t):>13}"
        for t in threads:
            head += f" {'sk/wasm×' + str(t):>11}"
        head += f" {'LML native':>14} {'LML wasm':>14} {'LML sklearn':>14} {'max rel Δ':>10}"
        print(head)
        for n in a.sizes:
            s = sk.get((n,))
            row = f"{n:>6}"
            for t in threads:
                row += f" {native[(n, t)]['seconds']:11.3f}"
            for t in threads:
                row += f" {wasm[(n, t)]['seconds']:10.3f}"
            row += f" {s['seconds']:10.3f}" if s else f" {'-':>10}"
            for t in threads:
                if s:
                    r = s["seconds"] / native[(n, t)]["seconds"]
                    ratios.setdefault((n, f"sk/native×{t}"), []).append(r)
                    row += f" {r:13.2f}"
                else:
                    row += f" {'-':>13}"
            for t in threads:
                if s:
                    r = s["seconds"] / wasm[(n, t)]["seconds"]
                    ratios.setdefault((n, f"sk/wasm×{t}"), []).append(r)
                    row += f" {r:11.2f}"
                else:
                    row += f" {'-':>11}"
            lw = [wasm[(n, t)]["lml"] for t in threads]
            row += f" {native[(n, threads[0])]['lml']:14.6f} {lw[0]:14.6f}"
            row += f" {s['lml']:14.6f}" if s else f" {'-':>14}"
            if s:
                ours = [native[(n, t)]["lml"] for t in threads] + lw
                row += f" {max(abs(l - s['lml']) for l in ours) / abs(s['lml']):10.1e}"
            if any(l != lw[0] for l in lw) or any(native[(n, t)]["lml"] != native[(n, threads[0])]["lml"] for t in threads):
                row += "  (LML differs between thread counts!)"
            print(row)
    if ratios:
        print(f"ratio ranges over {a.repeats} round(s) (>1: faster than scikit-learn)")
        for (n, what), v in sorted(ratios.items()):
            print(f"{n:>6} {what:>12} {min(v):6.2f} – {max(v):6.2f}")


if __name__ == "__main__":
    main()
