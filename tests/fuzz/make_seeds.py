#!/usr/bin/env python3
"""Hand-written seed inputs for the fuzz targets (valid requests of every shape the core takes,
and a few near-misses), written to corpus-raw/<target>/. Model and cascade *files* (they need
a fit) are written by the CLI when target/release/cascal exists (`cargo build --release`).
Usage:
    python3 tests/fuzz/make_seeds.py"""
import json, math, os, random, subprocess, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
random.seed(1)

def write(target, name, data):
    d = os.path.join(HERE, "corpus-raw", target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, (dict, list)):
        data = json.dumps(data, separators=(",", ":"))
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)

# --- csv: 3 option bytes + text
demo = open(os.path.join(ROOT, "web/demo/bench_vs_reference.csv"), "rb").read()
write("csv", "demo", b"\x00\x00\x00" + demo)
write("csv", "demo_deg", b"\x02\x07\x00" + demo)
write("csv", "demo_units", b"\x02\x00\x01y2|y3\n" + demo)
texts = [
    "ptb_z,theo_z\n0.1,0.2\n0.3,0.4\n",
    "ptb_z;theo_z\r\n0.1;0.2\r\n\r\n0.3;0.4\r\n",
    "ptb_z\ttheo_z\n0.1\t0.2\n\n\n0.3\t0.4",
    "\ufeff\"ptb_z\",\"theo_z\"\n\"0.1\", 0.2\n  0.3 ,\"0.4\"\n",
    "\"a,b\",c\n1,2\n",
    "a,b,c\n180,3600,2\n",
    "a,b\n1,x\n",
    "a,a\n1,2\n",
    "a,b\n1,2,3\n",
    "a,b\n1,NaN\n",
    "a,\n1,2\n",
    "cpa_z,cpa_x,ptb_z,ptb_x\n" + "".join(f"{i*3.6},{i*0.5},{i*3.61},{i*0.51}\n" for i in range(20)),
    "phi_z,phi_x,x_ops,y_ops,dtheta_z,dtheta_x\n0.1,0.2,1e-3,-2e-3,1e-4,2e-4\n0.2,0.3,1.5e-3,-2.5e-3,1e-4,3e-4\n",
    "d1,d2\n0.5,0.7\n-0.2,0.9\n",
    "y1,y2\n1e308,-1e308\n2,3\n",
]
for i, t in enumerate(texts):
    write("csv", f"text{i}", bytes([i % 6, (2 * i + 1) % 12, 0]) + t.encode())
write("csv", "units_line", b"\x00\x00\x01a|b|zz\na,b\n1,2\n")

# --- kernel specs
leaves = [
    {"type": "se", "variance": 1.0, "lengthscale": 0.5},
    {"type": "rbf", "lengthscale": [0.5, 2.0]},
    {"type": "matern32", "variance": 2.0, "lengthscale": 1.0, "dims": [1]},
    {"type": "matern52", "variance": 0.3, "lengthscale": [1.0, 3.0], "dims": [0, 2], "bounds": {"lengthscale": [0.1, 10]}},
    {"type": "periodic", "variance": 1e-6, "lengthscale": 1.0, "period": 6.283185307179586, "fixed": ["period"]},
    {"type": "periodic", "period": [6.283185307179586, 1.5707963267948966], "lengthscale": [1, 2], "dims": [0, 1]},
    {"type": "linear", "lengthscale": 2.0},
    {"type": "constant", "value": 0.5, "bounds": {"value": [1e-3, 10]}},
    {"type": "white", "variance": 1e-4},
]
for i, l in enumerate(leaves):
    write("kernel_spec", f"leaf{i}", l)
write("kernel_spec", "sum", {"type": "sum", "terms": [leaves[0], leaves[8]]})
write("kernel_spec", "product", {"type": "product", "factors": [leaves[4], {"type": "periodic", "period": 1.5707963267948966, "dims": [0], "fixed": ["period", "variance"]}]})
write("kernel_spec", "nested", {"type": "sum", "terms": [{"type": "product", "factors": [leaves[2], leaves[6]]}, leaves[7], leaves[3]]})
write("kernel_spec", "bad_bounds", {"type": "se", "lengthscale": 1e6})
write("kernel_spec", "bad_type", {"type": "sqexp"})

# --- budget specs
budgets = [
    {"freq": [1, 2, 3], "plant": {"num": [1], "den": [1, 1]}, "controller": {"num": [10], "den": [1, 0]}, "sources": [{"name": "s", "at": "sensor", "psd": {"white": 1e-6}}]},
    {"freq": {"from": 0.01, "to": 1000, "points": 200}, "plant": {"zeros": [], "poles": [0.0, [-1, 2], [-1, -2]], "gain": 5.0}, "controller": {"num": [3.0, 1.0], "den": [1.0, 2.0, 5.0]},
     "sources": [{"name": "ref", "at": "reference", "psd": {"freq": [0.5, 50.0, 200.0], "psd": [1e-9, 4e-9, 0.0]}},
                 {"name": "du", "at": "input", "psd": {"white": 1e-8}},
                 {"name": "dy", "at": "output", "psd": {"kernel": {"type": "matern32", "variance": 1e-6, "lengthscale": 0.1}, "speed": 0.5}},
                 {"name": "enc", "at": "sensor", "psd": {"kernel": {"type": "white", "variance": 1e-8}, "speed": 1.0, "dx": 0.01}}]},
    {"freq": [0.1, 1, 10, 100], "plant": {"freq": [0.1, 1, 10, 100], "re": [1, 0.5, 0.1, 0.01], "im": [0, -0.5, -0.3, -0.1]}, "controller": {"num": [1], "den": [1]},
     "sources": [{"name": "se", "at": "output", "psd": {"kernel": {"type": "se", "variance": 1e-6, "lengthscale": 0.2}, "speed": -2}}]},
]
for i, b in enumerate(budgets):
    write("budget", f"budget{i}", b)

# --- geometry
write("geometry", "null", "null")
write("geometry", "empty", {})
write("geometry", "ptb", {"ptb": {"mirrorOffset": [0, -0.3, 0]}})
write("geometry", "full", {
    "units": "m",
    "laser": {"position": [0.0, 0.3, 0.04], "direction": [0.0, -1.0, 0.0]},
    "staticMirror": {"center": [0.0, 0.0, 0.04], "normal": [0.0, 0.7071067811865475, -0.7071067811865475], "radius": 0.025},
    "cpa": {"azimuthOffset": [0.0, 0.0, -0.06], "elevationOffset": [-0.05, 0.0, 0.0], "azimuthMirror": {"normal": [-0.7071067811865475, 0.0, 0.7071067811865475], "radius": 0.0125}, "elevationMirror": {"normal": [0.7071067811865475, -0.7071067811865475, 0.0], "radius": 0.0125}},
    "ptb": {"mirrorOffset": [0.0, -0.2, 0.0], "mirror": {"normal": [0.0, 1.0, 0.0], "radius": 0.1}},
    "ops": {"center": [0.0, 0.05, 0.04], "normal": [0.0, -1.0, 0.0], "xAxis": [1.0, 0.0, 0.0], "halfWidth": 0.01},
})
write("geometry", "printed", {"cpa": {"azimuthMirror": {"normal": [0, -1, 1]}, "elevationMirror": {"normal": [1, 1, 0]}, "elevationOffset": [0, -0.05, 0]}})
write("geometry", "bad", {"ops": {"xAxis": [0, 1, 0]}})

# --- fit requests (gp_model) and cascade requests
xs = [i / 9 * 2 * math.pi for i in range(10)]
ys = [x + 1e-3 * math.sin(x) for x in xs]
fit = {"x": xs, "y": ys, "kernel": leaves[4], "mean": {"type": "input", "dim": 0}, "noise": {"type": "gaussian", "variance": 1e-8, "bounds": [1e-14, 1e-4]}, "optimize": {"restarts": 1, "seed": 0, "maxIter": 10}}
write("gp_model", "fit_periodic", fit)
write("gp_model", "fit_2d", {"x": [[0, 0], [1, 0], [0, 1], [1, 1], [0.5, 0.5]], "y": [0, 1, 1, 2, 1], "kernel": {"type": "sum", "terms": [{"type": "se", "lengthscale": [1, 1]}, {"type": "white", "variance": 0.01}]}, "optimize": False})
write("gp_model", "fit_fixed", {"x": {"data": [0, 1, 2, 3], "dims": 1}, "y": [0, 1, 0, 1], "kernel": {"type": "matern52"}, "noise": {"type": "fixed", "variances": [0.1, 0.1, 0.2, 0.1]}, "optimize": False})
write("gp_model", "fit_full", {"x": [0, 1, 2], "y": [0, 1, 0], "kernel": {"type": "se"}, "noise": {"type": "full", "covariance": [[1, 0.5, 0], [0.5, 1, 0], [0, 0, 1]], "variance": 1e-3}, "optimize": False, "jitter": {"initialRelative": 1e-10, "growth": 10, "maxRelative": 1e-4}})
write("gp_model", "fit_dup", {"x": [0, 0, 1, 1], "y": [0, 0, 1, 1], "kernel": {"type": "se"}, "noise": {"type": "none"}, "optimize": False})
y1 = [i / 14 * 2 * math.pi for i in range(15)]
y2 = [v + 2e-3 * math.sin(2 * v) for v in y1]
y3 = [v + 1e-3 * math.cos(v) for v in y2[:8]]
cas = {"stages": [{"input": y2[:8], "target": y3, "kernel": {"type": "periodic", "period": 6.283185307179586, "fixed": ["period"]}},
                  {"input": y1, "reference": y2, "kernel": {"type": "periodic", "period": 6.283185307179586, "fixed": ["period"]}}],
       "propagation": "full", "optimize": {"restarts": 0, "maxIter": 8}}
for mode in ["full", "literal", "diagonal", "none"]:
    c = dict(cas); c["propagation"] = mode
    write("cascade", f"request_{mode}", c)
c = dict(cas); c["warmStart"] = True
write("cascade", "request_warm", c)
write("cascade", "request_3stage", {"stages": [{"input": [0, 1, 2, 3], "target": [0, 1.1, 2, 3.1]}, {"input": [0, 1, 2, 3, 4], "reference": [0, 1, 2, 3, 3.5]}, {"input": [0, 1, 2], "reference": [0, 1, 2]}], "optimize": False})

# --- model and cascade files, through the CLI
cli = os.path.join(ROOT, "target/release/cascal")
if os.path.exists(cli):
    raw = os.path.join(HERE, "corpus-raw")
    demo_csv = os.path.join(ROOT, "web/demo/bench_vs_reference.csv")
    with tempfile.TemporaryDirectory() as tmp:
        s0 = os.path.join(tmp, "s0.csv"); s1 = os.path.join(tmp, "s1.csv")
        open(s0, "w").write("y2,y3\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(y2[:8], y3)))
        open(s1, "w").write("y1,y2\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(y1, y2)))
        run = lambda *a: subprocess.run([cli, *a], check=True)
        per = '{"type":"periodic","period":6.283185307179586,"fixed":["period"]}'
        run("fit", "--x", "y2", "--y", "y3", "--kernel", per, "--mean", '{"type":"input","dim":0}', "--restarts", "1", "-o", f"{raw}/gp_model/model_demo", demo_csv)
        run("fit", "--x", "y2", "--y", "y3", "--kernel", '{"type":"sum","terms":[{"type":"se"},{"type":"white","variance":1e-4}]}', "--noise", '{"type":"none"}', "--no-optimize", "-o", f"{raw}/gp_model/model_white", demo_csv)
        run("fit", "--x", "y1", "--y", "y2", "--kernel", '{"type":"matern32"}', "--noise", '{"type":"gaussian","variance":1e-6,"fixed":true}', "--no-optimize", "-o", f"{raw}/gp_model/model_m32", s1)
        for mode in ["full", "literal", "diagonal", "none"]:
            spec = {"stages": [{"csv": s0, "input": ["y2"], "target": "y3", "kernel": json.loads(per)},
                               {"csv": s1, "input": ["y1"], "reference": ["y2"], "kernel": json.loads(per)}],
                    "propagation": mode, "optimize": {"restarts": 0, "maxIter": 8}}
            sp = os.path.join(tmp, f"spec_{mode}.json"); json.dump(spec, open(sp, "w"))
            run("cascade", "-o", f"{raw}/cascade/file_{mode}", sp)
