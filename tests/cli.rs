//! The CLI end to end on CSV files (native only): `cascal cascade` with the CPA preset from
//! two user CSVs in the documented column names, then `cascal predict` with the cascade file;
//! the CSV it writes equals the library's prediction from the same file; a lookup-table file
//! predicts too; `cascal export` and `cascal plan` write what the library computes.

#[path = "it/common.rs"]
mod common;

use cascal::cascade::Cascade;
use cascal::cpa::{simulate_cpa, CpaOptions};
use cascal::export::Correction;
use cascal::gp::{Engine, FitOptions, GpModel, Mean, Noise};
use cascal::kernels::parse_kernel;
use cascal::plan::{plan_calibration, PlanRequest};
use cascal::Points;
use common::assert_close;
use serde_json::{json, Value};
use std::process::Command;

fn write_csv(path: &std::path::Path, header: &str, rows: impl Iterator<Item = Vec<f64>>) {
    let mut text = format!("{header}\n");
    for r in rows {
        text.push_str(&r.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(","));
        text.push('\n');
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn cascade_with_the_cpa_preset_then_predict() {
    let dir = std::env::temp_dir().join(format!("cascal-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let s = simulate_cpa(CpaOptions { seed: 2, teeth: 2, n2: 25, n1: 1600 }).unwrap();
    let row2 = |p: &cascal::Points, i: usize| p.row(i).to_vec();
    write_csv(
        &dir.join("ptb_theodolite.csv"),
        "ptb_z,ptb_x,theo_z,theo_x",
        (0..25).map(|i| {
            [row2(&s.stage0.ptb, i), vec![s.stage0.theodolite[0][i], s.stage0.theodolite[1][i]]]
                .concat()
        }),
    );
    write_csv(
        &dir.join("cpa_ptb.csv"),
        "cpa_z,cpa_x,ptb_z,ptb_x",
        (0..1600).map(|i| [row2(&s.stage1.cpa, i), row2(&s.stage1.ptb, i)].concat()),
    );
    write_csv(&dir.join("held.csv"), "cpa_z,cpa_x", (0..1600).map(|i| row2(&s.held_out.cpa, i)));
    let spec = serde_json::json!({
        "preset": {"cpa": {"axis": "x", "teeth": 2}},
        "stages": [
            {"csv": "ptb_theodolite.csv", "input": ["ptb_z", "ptb_x"], "target": "theo_x", "optimize": {"restarts": 0, "maxIter": 15}},
            {"csv": "cpa_ptb.csv", "input": ["cpa_z", "cpa_x"], "reference": ["ptb_z", "ptb_x"], "optimize": {"restarts": 0, "maxIter": 15}},
        ]
    });
    std::fs::write(dir.join("spec.json"), spec.to_string()).unwrap();
    let bin = env!("CARGO_BIN_EXE_cascal");
    let out = Command::new(bin)
        .args([
            "cascade",
            dir.join("spec.json").to_str().unwrap(),
            "-o",
            dir.join("cascade.json").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let (stdout, stderr) =
        (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "cascade: {stdout}\n{stderr}");
    assert!(stdout.contains("engines dense"), "{stdout}");
    assert!(
        stderr.contains("stages[0]: 25 rows on the dense engine")
            && stderr.contains("stages[1]: 1600 rows on the"),
        "{stderr}"
    );
    let out = Command::new(bin)
        .args([
            "predict",
            dir.join("cascade.json").to_str().unwrap(),
            dir.join("held.csv").to_str().unwrap(),
            "--x",
            "cpa_z,cpa_x",
            "-o",
            dir.join("pred.csv").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "predict: {}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(dir.join("pred.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "cpa_z,cpa_x,mean,std,latent_std,noise_std,upstream_std");
    let cascade = Cascade::from_json(
        &serde_json::from_str(&std::fs::read_to_string(dir.join("cascade.json")).unwrap()).unwrap(),
    )
    .unwrap();
    let p = cascade.predict(&s.held_out.cpa, false).unwrap();
    let truth = s.held_out.truth_axis(1);
    let mut inside = 0;
    for (i, line) in lines.enumerate() {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(v[2], p.mean[i], "mean[{i}] as the library predicts from the same file");
        assert_eq!(v[3], p.variance[i].sqrt(), "std[{i}]");
        assert!(
            (v[3] * v[3] - (v[4] * v[4] + v[5] * v[5] + v[6] * v[6])).abs() <= 1e-12 * v[3] * v[3],
            "band parts at {i}"
        );
        inside += ((v[2] - truth[i]).abs() <= 2.5758293035489004 * v[3]) as usize;
    }
    assert!(inside >= 1520, "99 % band holds the truth at {inside} of 1600 held-out points");
    // a lookup-table file (Alternative 2): mean only, as the library predicts
    let lut = cascal::lookup::CpaLookup::fit(
        &s.stage0.ptb,
        &s.stage0.theodolite[1],
        &s.stage1.cpa,
        &s.stage1.ptb,
        1,
    )
    .unwrap();
    std::fs::write(dir.join("lut.json"), serde_json::to_string(&lut.to_json()).unwrap()).unwrap();
    let out = Command::new(bin)
        .args([
            "predict",
            dir.join("lut.json").to_str().unwrap(),
            dir.join("held.csv").to_str().unwrap(),
            "--x",
            "cpa_z,cpa_x",
            "-o",
            dir.join("lut.csv").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "predict lookup: {}", String::from_utf8_lossy(&out.stderr));
    let want = lut.predict(&s.held_out.cpa);
    let text = std::fs::read_to_string(dir.join("lut.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "cpa_z,cpa_x,mean");
    for (i, line) in lines.enumerate() {
        assert_eq!(
            line.rsplit(',').next().unwrap().parse::<f64>().unwrap(),
            want[i],
            "lookup mean[{i}]"
        );
    }
    // the calibration report of the cascade file and its two CSVs: the same bytes twice apart
    // from the date line, the files' SHA-256 and rows, a bad file named with its line
    let report = |date: &str, out: &str, data: &[&str]| {
        let mut args = vec![
            "report".to_string(),
            dir.join("cascade.json").to_str().unwrap().to_string(),
            "--date".into(),
            date.into(),
            "-o".into(),
            dir.join(out).to_str().unwrap().to_string(),
            "--data".into(),
        ];
        args.extend(data.iter().map(|d| dir.join(d).to_str().unwrap().to_string()));
        Command::new(bin).args(&args).output().unwrap()
    };
    let csvs = ["ptb_theodolite.csv", "cpa_ptb.csv"];
    for (date, out) in
        [("2026-12-18", "r1.html"), ("2026-12-18", "r2.html"), ("2027-01-01", "r3.html")]
    {
        let o = report(date, out, &csvs);
        assert!(o.status.success(), "report: {}", String::from_utf8_lossy(&o.stderr));
    }
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let (r1, r3) = (read("r1.html"), read("r3.html"));
    assert_eq!(r1, read("r2.html"), "the same inputs, the same bytes");
    let differ: Vec<_> = r1.lines().zip(r3.lines()).filter(|(a, b)| a != b).collect();
    assert_eq!(differ.len(), 1, "only the date line: {differ:?}");
    let csv_bytes = std::fs::read(dir.join("cpa_ptb.csv")).unwrap();
    assert!(r1.contains(&cascal::report::sha256_hex(&csv_bytes)));
    assert!(r1.contains("1600 rows, 4 columns"));
    assert!(
        r1.contains(&cascal::report::sha256_hex(&std::fs::read(dir.join("cascade.json")).unwrap()))
    );
    std::fs::write(dir.join("broken.csv"), "cpa_z,cpa_x\n1,2\n3\n").unwrap();
    let o = report("d", "r4.html", &["broken.csv"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("broken.csv") && err.contains("line 3"), "{err}");
    // a bad spec names the field
    std::fs::write(
        dir.join("bad.json"),
        serde_json::json!({"preset": {"cpa": {"axis": "y"}}, "stages": []}).to_string(),
    )
    .unwrap();
    let out = Command::new(bin)
        .args([
            "cascade",
            dir.join("bad.json").to_str().unwrap(),
            "-o",
            dir.join("x.json").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("preset.cpa.axis"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `cascal mc --shard k/n` and `cascal merge`: the shards of a Monte Carlo (in any order, of
/// uneven sizes) merge into the unsplit run's result file, byte for byte; shards that do not
/// join up, or of another seed, are refused naming the shard.
#[test]
fn monte_carlo_shards_merge_into_the_unsplit_result() {
    let dir = std::env::temp_dir().join(format!("cascal-cli-mc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bin = env!("CARGO_BIN_EXE_cascal");
    let path = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let mc = |extra: &[&str], out: &str| {
        let mut args =
            vec!["mc", "--case", "2.2", "--runs", "7", "--seed", "4", "--restarts0", "0", "--out"];
        let out = path(out);
        args.push(&out);
        args.extend_from_slice(extra);
        let o = Command::new(bin).args(&args).output().unwrap();
        assert!(o.status.success(), "mc {extra:?}: {}", String::from_utf8_lossy(&o.stderr));
    };
    mc(&[], "all.json");
    for k in 1..=3 {
        mc(&["--shard", &format!("{k}/3")], &format!("shard{k}.json"));
    }
    // shards given out of order
    let o = Command::new(bin)
        .args([
            "merge",
            &path("shard3.json"),
            &path("shard1.json"),
            &path("shard2.json"),
            "-o",
            &path("merged.json"),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "merge: {}", String::from_utf8_lossy(&o.stderr));
    let (all, merged) = (
        std::fs::read_to_string(path("all.json")).unwrap(),
        std::fs::read_to_string(path("merged.json")).unwrap(),
    );
    assert_eq!(merged, all, "the merged shards are the unsplit result, byte for byte");
    let shard1: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path("shard1.json")).unwrap()).unwrap();
    assert_eq!(
        (shard1["firstRun"].as_u64(), shard1["runs"].as_u64()),
        (Some(0), Some(2)),
        "shard 1/3 of 7 runs: runs 0..2"
    );
    // a gap (shard 2 missing) names the shard and the run it expected
    let o = Command::new(bin)
        .args(["merge", &path("shard1.json"), &path("shard3.json"), "-o", &path("x.json")])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("shards[1]") && e.contains("runs from 2 on"), "{e}");
    let o = Command::new(bin)
        .args(["mc", "--case", "2.2", "--runs", "7", "--shard", "4/3", "--out", &path("x.json")])
        .output()
        .unwrap();
    assert!(
        !o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--shard: expected k/n")
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Every ```sh block of README.md runs, read from the Markdown itself so that the CLI examples
/// cannot drift from the code. The conventions (README.md's "Examples" states them in one
/// sentence):
/// - A block whose info string is `sh` (or `bash`, `shell`) is one example; one tagged
///   `sh setup` (the fresh-machine and install commands) is not run: CI is that command.
/// - The blocks run with `bash` under `set -euo pipefail`, in README order, in one scratch
///   folder (a user's terminal session: a later block may use an earlier one's files) that
///   holds a copy of the repo's `web/demo/`, so paths read as from the repo root; the folder
///   of the built `cascal` comes first on PATH. A block states what it expects itself
///   (`test -s out.json`, `grep -q …`); it fails the test when it exits non-zero.
/// - Monte Carlo run counts are scaled down: every `--runs N` becomes `--runs 8`.
/// - `parallel` (GNU parallel) is provided as a shell function when it is not installed:
///   `parallel CMD… ::: ARGS…` runs CMD once per ARG, one after the other, with `{}` replaced
///   by the ARG.
/// - A SLURM array script (a block with a `#SBATCH --array=A-B` line) runs once per index
///   A..=B with `SLURM_ARRAY_TASK_ID` set, one after the other.
#[test]
fn readme_shell_examples_run() {
    // the repository root: this test belongs to crate/cli
    let repo = &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(repo.join("README.md")).unwrap();
    let blocks = shell_blocks(&readme);
    assert!(blocks.iter().any(|b| !b.setup), "README.md: no ```sh example found");
    assert!(
        blocks.iter().any(|b| b.setup && b.code.contains("bash .ci/test")),
        "README.md: the set-up block (```sh setup) names bash .ci/test"
    );
    let dir = std::env::temp_dir().join(format!("cascal-readme-sh-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    copy_dir(&repo.join("web/demo"), &dir.join("web/demo"));
    let bin_dir = std::path::Path::new(env!("CARGO_BIN_EXE_cascal")).parent().unwrap();
    let path = format!("{}:{}", bin_dir.display(), std::env::var("PATH").unwrap_or_default());
    let prelude = r#"set -euo pipefail
if ! command -v parallel > /dev/null; then
  parallel() {
    local cmd=()
    while [ "$#" -gt 0 ] && [ "$1" != ":::" ]; do cmd+=("$1"); shift; done
    [ "$#" -gt 0 ] || { echo "parallel stand-in: expected ::: ARGS" >&2; return 2; }
    shift
    local arg
    for arg in "$@"; do "${cmd[@]//\{\}/$arg}"; done
  }
fi
"#;
    for b in blocks.iter().filter(|b| !b.setup) {
        let script = format!("{prelude}{}\n", scale_runs(&b.code, 8));
        let indices =
            slurm_array(&b.code).map_or(vec![None], |(lo, hi)| (lo..=hi).map(Some).collect());
        for id in indices {
            let mut cmd = Command::new("bash");
            cmd.arg("-c").arg(&script).current_dir(&dir).env("PATH", &path);
            if let Some(id) = id {
                cmd.env("SLURM_ARRAY_TASK_ID", id.to_string());
            }
            let out = cmd.output().unwrap();
            assert!(
                out.status.success(),
                "README.md:{} (SLURM_ARRAY_TASK_ID {id:?}) failed:\n{script}\n--- stdout\n{}\n--- stderr\n{}",
                b.line,
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A fenced shell block of a Markdown file: its code, the line of its opening fence, and
/// whether it is tagged `setup` (shown, not run).
struct ShellBlock {
    code: String,
    line: usize,
    setup: bool,
}

/// The ```sh / ```bash / ```shell blocks (any further words in the info string are tags).
fn shell_blocks(markdown: &str) -> Vec<ShellBlock> {
    let mut blocks = Vec::new();
    let mut lines = markdown.lines().enumerate();
    while let Some((i, l)) = lines.next() {
        let t = l.trim_start();
        let indent = l.len() - t.len();
        let fence: String = t.chars().take_while(|&c| c == '`' || c == '~').collect();
        if fence.len() < 3 || fence.chars().any(|c| c != fence.chars().next().unwrap()) {
            continue;
        }
        let info = &t[fence.len()..];
        if fence.starts_with('`') && info.contains('`') {
            continue; // inline code at the start of a line, not a fence (CommonMark)
        }
        let info: Vec<&str> = info.split_whitespace().collect();
        let mut code = Vec::new();
        for (_, body) in lines.by_ref() {
            if body.trim_start().starts_with(&fence) {
                break;
            }
            code.push(body.get(indent..).unwrap_or(body.trim_start()));
        }
        if matches!(info.first(), Some(&("sh" | "bash" | "shell"))) {
            blocks.push(ShellBlock {
                code: code.join("\n"),
                line: i + 1,
                setup: info[1..].contains(&"setup"),
            });
        }
    }
    blocks
}

/// `--runs N` (N a literal count) → `--runs {runs}` everywhere in `code`.
fn scale_runs(code: &str, runs: usize) -> String {
    let (mut out, mut rest) = (String::new(), code);
    while let Some(at) = rest.find("--runs ") {
        let after = &rest[at + "--runs ".len()..];
        let digits = after.len() - after.trim_start_matches(|c: char| c.is_ascii_digit()).len();
        out.push_str(&rest[..at]);
        if digits > 0 {
            out.push_str(&format!("--runs {runs}"));
        } else {
            out.push_str("--runs "); // not a literal count: left as written
        }
        rest = &after[digits..];
    }
    out + rest
}

/// The index range of a `#SBATCH --array=A-B` line (also `--array A-B`), if any.
fn slurm_array(code: &str) -> Option<(usize, usize)> {
    code.lines().filter(|l| l.trim_start().starts_with("#SBATCH")).find_map(|l| {
        let spec = l.split_once("--array")?.1.trim_start_matches(['=', ' ']);
        let spec = spec.split_whitespace().next()?.split('%').next()?;
        let (lo, hi) = spec.split_once('-').unwrap_or((spec, spec));
        Some((lo.parse().ok()?, hi.parse().ok()?))
    })
}

fn copy_dir(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn markdown_shell_blocks_and_their_rewrites() {
    let md = "a\n```` ```sh ```` inline\n```sh setup\nbash .ci/test\n```\n\n  ```sh\n  cascal mc --runs 1000000 --seed 1\n  ```\n~~~bash\n#SBATCH --array=3-5%2\n~~~\n```js\nx\n```\n";
    let b = shell_blocks(md);
    assert_eq!(
        b.iter().map(|b| (b.code.as_str(), b.line, b.setup)).collect::<Vec<_>>(),
        [
            ("bash .ci/test", 3, true),
            ("cascal mc --runs 1000000 --seed 1", 7, false),
            ("#SBATCH --array=3-5%2", 10, false)
        ]
    );
    assert_eq!(scale_runs(&b[1].code, 8), "cascal mc --runs 8 --seed 1");
    assert_eq!(scale_runs("--runs 5 a --runs 70", 2), "--runs 2 a --runs 2");
    assert_eq!(scale_runs("--runs \"$N\"", 2), "--runs \"$N\"");
    assert_eq!(slurm_array(&b[2].code), Some((3, 5)));
    assert_eq!(slurm_array("#SBATCH --time=1:00\n#SBATCH --array 1-100"), Some((1, 100)));
    assert_eq!(slurm_array("echo --array=1-2"), None);
}

#[test]
fn fit_saves_the_model_at_the_optimum_asked_for() {
    // se + se on a slow drift plus a fast ripple: two optima (the terms swap roles)
    let dir = std::env::temp_dir().join(format!("cascal-cli-optimum-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let n = 80;
    write_csv(
        &dir.join("two_scale.csv"),
        "x,y",
        (0..n).map(|k| {
            let t = k as f64 / (n - 1) as f64;
            let tau = std::f64::consts::TAU;
            let y = (tau * 0.7 * t).sin()
                + 0.3 * (tau * 9.0 * t).sin()
                + 0.01 * (1234.567 * k as f64).sin();
            vec![t, y]
        }),
    );
    let kernel = r#"{"type": "sum", "terms": [{"type": "se", "variance": 1.0, "lengthscale": 0.3},
        {"type": "se", "variance": 0.1, "lengthscale": 0.03}]}"#;
    let noise = r#"{"type": "gaussian", "variance": 1e-4}"#;
    let bin = env!("CARGO_BIN_EXE_cascal");
    let fit = |extra: &[&str], out: &str| {
        let csv = dir.join("two_scale.csv");
        let out = dir.join(out);
        let mut args = vec!["fit", csv.to_str().unwrap(), "--x", "x", "--y", "y"];
        args.extend(["--kernel", kernel, "--noise", noise, "--restarts", "8", "--seed", "1"]);
        args.extend(extra);
        args.extend(["-o", out.to_str().unwrap()]);
        let o = Command::new(bin).args(&args).output().unwrap();
        (
            o.status.success(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (ok, stdout, stderr) = fit(&[], "best.json");
    assert!(ok, "{stdout}\n{stderr}");
    assert!(stdout.contains("distinct optima:"), "{stdout}");
    let best: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("best.json")).unwrap()).unwrap();
    let optima = best["fit"]["optimizer"]["optima"].as_array().unwrap();
    assert!(optima.len() >= 2, "{optima:?}");
    let (ok, stdout, stderr) = fit(&["--optimum", "2"], "second.json");
    assert!(ok, "{stdout}\n{stderr}");
    assert!(stdout.contains("at optimum 2, log marginal likelihood"), "{stdout}");
    assert!(stderr.contains("not its best"), "{stderr}");
    let second = cascal::gp::GpModel::from_json(
        &serde_json::from_str(&std::fs::read_to_string(dir.join("second.json")).unwrap()).unwrap(),
    )
    .unwrap();
    assert_eq!(second.report().optimum, 1);
    let value = optima[1]["value"].as_f64().unwrap();
    assert!((second.log_marginal_likelihood() - value).abs() < 1e-8 * value.abs());
    let (ok, _, stderr) = fit(&["--optimum", "99"], "none.json");
    assert!(
        !ok && stderr.contains("--optimum 99") && stderr.contains("distinct optima"),
        "{stderr}"
    );
    let (ok, _, stderr) = fit(&["--optimum", "0"], "none.json");
    assert!(!ok && stderr.contains("--optimum"), "{stderr}");
    // the starts on 1 and 3 threads: the same optimisation, start for start
    let read = |f: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(f)).unwrap()).unwrap()
    };
    for (threads, file) in [("1", "one.json"), ("3", "three.json")] {
        let (ok, stdout, stderr) = fit(&["--threads", threads], file);
        assert!(ok, "{stdout}\n{stderr}");
    }
    let (one, three) = (read("one.json"), read("three.json"));
    assert_eq!(one["fit"]["optimizer"], three["fit"]["optimizer"]);
    assert_eq!(one["fit"]["optimizer"], best["fit"]["optimizer"]);
    assert_eq!(one["kernel"], three["kernel"]);
    let (ok, _, stderr) = fit(&["--threads", "0"], "none.json");
    assert!(!ok && stderr.contains("--threads"), "{stderr}");
}

#[test]
fn fit_runs_a_long_sweeps_starts_on_a_subset() {
    let dir = std::env::temp_dir().join(format!("cascal-cli-subsample-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let n = 1200;
    let csv = dir.join("sweep.csv");
    write_csv(
        &csv,
        "x,y",
        (0..n).map(|k| {
            let t = k as f64 / 40.0;
            vec![t, (0.8 * t).sin() + 0.02 * ((k as f64 * 0.618_034).fract() - 0.5)]
        }),
    );
    let bin = env!("CARGO_BIN_EXE_cascal");
    let fit = |subsample: &str, out: &str| {
        let out = dir.join(out);
        let o = Command::new(bin)
            .args(["fit", csv.to_str().unwrap(), "--x", "x", "--y", "y"])
            .args(["--kernel", r#"{"type": "matern52", "lengthscale": 2.0}"#])
            .args(["--engine", "statespace", "--restarts", "1", "--subsample", subsample])
            .args(["-o", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let file: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
        (String::from_utf8_lossy(&o.stdout).into_owned(), file)
    };
    let lml = |f: &serde_json::Value| f["fit"]["logMarginalLikelihood"].as_f64().unwrap();
    let (stdout, all) = fit("0", "all.json");
    assert!(!stdout.contains("subset: "), "{stdout}");
    assert!(all["fit"]["optimizer"].get("subsample").is_none());
    let (stdout, file) = fit("300", "subset.json");
    // 2 starts on every 4th row, then the refinement on all
    assert!(stdout.contains("starts 0-1 on 300 of 1200 rows (one in 4"), "{stdout}");
    assert!(stdout.contains("subset: "), "{stdout}");
    let sub = &file["fit"]["optimizer"]["subsample"];
    assert_eq!((sub["rows"].as_u64(), sub["stride"].as_u64()), (Some(300), Some(4)));
    assert_eq!(sub["rejected"], false, "{stdout}");
    let (a, b) = (lml(&file), lml(&all));
    assert!((a - b).abs() < 1e-6 * b.abs(), "{a} vs {b}");
    // a "noise" that the stride aliases into a smooth ripple: on every 4th row the likelihood
    // prefers an interpolant, the refinement moves far from it, and every start runs again on
    // all rows (the same optimisation as without a subset)
    write_csv(
        &csv,
        "x,y",
        (0..n).map(|k| {
            let t = k as f64 / 40.0;
            vec![t, (0.8 * t).sin() + 0.02 * (4321.5 * k as f64).sin()]
        }),
    );
    let (stdout, bad) = fit("300", "aliased-subset.json");
    let (_, bad_all) = fit("0", "aliased-all.json");
    assert_eq!(bad["fit"]["optimizer"]["subsample"]["rejected"], true, "{stdout}");
    assert!(stdout.contains("then every start again on all rows"), "{stdout}");
    assert_eq!(lml(&bad), lml(&bad_all));
    let warnings = bad["fit"]["warnings"].as_array().unwrap();
    assert!(warnings.iter().any(|w| w.as_str().unwrap().contains("misrepresents")), "{warnings:?}");
    // the dense engine's subset is a seeded random sample, which no stride aliases: it
    // carries over to all rows
    let rows = dir.join("dense.csv");
    write_csv(
        &rows,
        "x,y",
        (0..700).map(|k| {
            let t = k as f64 / 40.0;
            vec![t, (0.8 * t).sin() + 0.02 * (4321.5 * k as f64).sin()]
        }),
    );
    let dense = |subsample: Option<&str>, out: &str| {
        let out = dir.join(out);
        let mut c = Command::new(bin);
        c.args(["fit", rows.to_str().unwrap(), "--x", "x", "--y", "y"])
            .args(["--kernel", r#"{"type": "matern52", "lengthscale": 2.0}"#])
            .args(["--engine", "dense", "--restarts", "1", "-o", out.to_str().unwrap()]);
        if let Some(s) = subsample {
            c.args(["--subsample", s]);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let file: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
        (String::from_utf8_lossy(&o.stdout).into_owned(), file)
    };
    let (stdout, sampled) = dense(Some("300"), "dense-subset.json");
    assert!(stdout.contains("starts 0-1 on 234 of 700 rows (one in 3, at random"), "{stdout}");
    let sub = &sampled["fit"]["optimizer"]["subsample"];
    assert_eq!((sub["random"].as_bool(), sub["rejected"].as_bool()), (Some(true), Some(false)));
    // 700 rows: under twice the default 500, every start on all rows
    let (stdout, every) = dense(None, "dense-all.json");
    assert!(!stdout.contains("subset: "), "{stdout}");
    let (a, b) = (lml(&sampled), lml(&every));
    assert!((a - b).abs() < 1e-6 * b.abs(), "{a} vs {b}");
}

#[test]
fn cli_exports_a_model_file() {
    let dir = std::env::temp_dir().join(format!("cascal-export-{}-cli", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let m = common::periodic_model_1d(Engine::Fourier);
    let model = dir.join("model.json");
    std::fs::write(&model, serde_json::to_string(&m.to_json()).unwrap()).unwrap();
    let bin = env!("CARGO_BIN_EXE_cascal");
    let run =
        |args: &[&str]| Command::new(bin).arg("export").arg(&model).args(args).output().unwrap();
    let out_json = dir.join("corr.json");
    let o = run(&["--format", "json", "-o", out_json.to_str().unwrap()]);
    let summary = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        summary.contains("trig") && summary.contains("terms") && summary.contains("band"),
        "{summary}"
    );
    let c = Correction::from_json(
        &serde_json::from_str(&std::fs::read_to_string(&out_json).unwrap()).unwrap(),
    )
    .unwrap();
    assert!(
        (c.evaluate(&[1.0])
            - m.predict_mean(&Points::from_column(vec![1.0], "q").unwrap()).unwrap()[0])
            .abs()
            < 1e-12
    );
    let out_h = dir.join("corr.h");
    let o = run(&[
        "--format",
        "c",
        "-o",
        out_h.to_str().unwrap(),
        "--kind",
        "table",
        "--max-deviation",
        "1e-7",
        "--interpolation",
        "linear",
        "--prefix",
        "axis_z",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(summary.contains("table") && summary.contains("points"), "{summary}");
    let h = std::fs::read_to_string(&out_h).unwrap();
    assert!(
        h.contains("#ifndef AXIS_Z_CORRECTION_H")
            && h.contains("axis_z_correction_f")
            && !h.contains("cascal_")
    );
    let out_csv = dir.join("corr.csv");
    let o = run(&["--format", "csv", "-o", out_csv.to_str().unwrap(), "--points", "32"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read_to_string(&out_csv).unwrap().contains("x_0,value,b,c,d"));
    // bad input: a message naming the field, exit code 1
    let o = run(&["--format", "json", "-o", out_json.to_str().unwrap(), "--max-deviation", "0"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("maxDeviation"));
    let o = run(&["--format", "c", "-o", out_h.to_str().unwrap(), "--prefix", "1x"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("prefix"));
}

#[test]
fn cli_plan_prints_the_table_and_writes_the_plan_csv() {
    use std::process::Command;
    let dir = std::env::temp_dir().join(format!("cascal-plan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let x: Vec<f64> = (0..41).map(|i| i as f64 * 0.025).collect();
    let mut csv = String::from("theta,unused\n");
    for v in &x {
        csv.push_str(&format!("{v:?},0\n"));
    }
    std::fs::write(dir.join("cand.csv"), csv).unwrap();
    let kernel = json!({"type": "se", "variance": 1.0, "lengthscale": 0.1});
    let noise = json!({"type": "gaussian", "variance": 1e-4, "fixed": true});
    let req = json!({"kernel": kernel, "noise": noise, "existing": [0.2], "candidates": {"csv": "cand.csv", "columns": ["theta"]},
        "metric": {"type": "rmsStd"}, "maxPoints": 4});
    std::fs::write(dir.join("req.json"), req.to_string()).unwrap();
    let bin = env!("CARGO_BIN_EXE_cascal");
    let out = Command::new(bin)
        .args([
            "plan",
            dir.join("req.json").to_str().unwrap(),
            "--csv",
            dir.join("plan.csv").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("plan: 4 points by greedy on rmsStd"), "{stdout}");
    let mut lib_req = req.clone();
    lib_req["candidates"] = json!(x);
    let lib = plan_calibration(&PlanRequest::from_json(&lib_req).unwrap()).unwrap();
    let text = std::fs::read_to_string(dir.join("plan.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("order,candidate,theta,metric"));
    for (k, l) in lines.enumerate() {
        let cells: Vec<&str> = l.split(',').collect();
        assert_eq!(cells[1].parse::<usize>().unwrap(), lib.indices[k]);
        assert_close(cells[3].parse::<f64>().unwrap(), lib.metric[k + 1], 1e-15, 0.0, "CSV metric");
    }
    // on a saved model, as JSON
    let model = GpModel::fit(
        Points::from_column(vec![0.2], "x").unwrap(),
        vec![0.0],
        parse_kernel(&kernel).unwrap(),
        Mean::Zero,
        Noise::from_spec(&noise).unwrap(),
        &FitOptions { optimize: None, ..FitOptions::default() },
    )
    .unwrap();
    std::fs::write(dir.join("model.json"), model.to_json().to_string()).unwrap();
    let mreq = json!({"candidates": x, "metric": {"type": "rmsStd"}, "maxPoints": 4});
    std::fs::write(dir.join("mreq.json"), mreq.to_string()).unwrap();
    let out = Command::new(bin)
        .args([
            "plan",
            dir.join("mreq.json").to_str().unwrap(),
            "--model",
            dir.join("model.json").to_str().unwrap(),
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["indices"], json!(lib.indices));
    // a bad request names the field
    std::fs::write(
        dir.join("bad.json"),
        json!({"candidates": x, "metric": {"type": "rmsStd"}}).to_string(),
    )
    .unwrap();
    let out = Command::new(bin)
        .args([
            "plan",
            dir.join("bad.json").to_str().unwrap(),
            "--model",
            dir.join("model.json").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("maxPoints"));
}

/// `cascal sweeps` on a scope-like export (units in the headers, a velocity column): the
/// directions found, both ways of fitting them apart compared, the ISO 230-2 reversal
/// printed, and the report written is the library's on the same columns.
#[test]
fn sweeps_calibrates_a_bidirectional_record() {
    let dir = std::env::temp_dir().join(format!("cascal-cli-sweeps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = include_str!("fixtures/real/amci_resolver_el7211.csv");
    let t = cascal::io::parse_csv(text, "amci", &cascal::io::CsvOptions::default()).unwrap();
    let col = |c: &str| t.column(c).unwrap().to_vec();
    let (reference, sensor, velocity, run) =
        (col("reference_deg"), col("sensor_deg"), col("velocity_deg_s"), col("run"));
    let rows: Vec<usize> = (0..t.rows).filter(|&i| run[i] == 0.0 && i % 8 == 0).collect();
    write_csv(
        &dir.join("scope.csv"),
        "Stepper [deg],Velocity [deg/s],Resolver [deg]",
        rows.iter().map(|&i| vec![reference[i], velocity[i], sensor[i]]),
    );
    let out = Command::new(env!("CARGO_BIN_EXE_cascal"))
        .args(["sweeps", "scope.csv", "--reference", "Stepper", "--sensor", "Resolver"])
        .args(["--velocity", "Velocity", "--out", "sweeps.json"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("2 sweeps (1 increasing, 1 decreasing)"), "{stdout}");
    assert!(stdout.contains("perDirection") && stdout.contains("directionInput"), "{stdout}");
    assert!(stdout.contains("reversal B ="), "{stdout}");
    let file: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweeps.json")).unwrap()).unwrap();
    let deg = std::f64::consts::PI / 180.0;
    let pick = |v: &[f64]| rows.iter().map(|&i| v[i] * deg).collect::<Vec<f64>>();
    let columns = cascal::sweeps::Columns {
        reference: Some(pick(&reference)),
        sensor: Some(pick(&sensor)),
        velocity: Some(pick(&velocity)),
        time: None,
    };
    let lib = cascal::sweeps::CalibrateRequest::from_json_with(&json!({}), columns)
        .unwrap()
        .calibrate()
        .unwrap();
    let report = &file["report"];
    assert_eq!(report["chosen"], json!(lib.report.chosen));
    assert_eq!(report["used"], json!(lib.report.used));
    for (i, s) in lib.report.scores.iter().enumerate() {
        assert_close(report["scores"][i]["cvRms"].as_f64().unwrap(), s.cv_rms, 1e-9, 0.0, "cvRms");
    }
    let maps = file["maps"].as_object().unwrap();
    assert!(maps.contains_key("increasing") || maps.contains_key("directionInput"), "{maps:?}");
    std::fs::remove_dir_all(&dir).ok();
}
