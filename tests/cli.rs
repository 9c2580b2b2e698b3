//! The CLI end to end on CSV files (native only): `cascal cascade` with the CPA preset from
//! two user CSVs in the documented column names, then `cascal predict` with the cascade file;
//! the CSV it writes equals the library's prediction from the same file; a lookup-table file
//! predicts too.
#![cfg(not(target_arch = "wasm32"))]

use cascal::cascade::Cascade;
use cascal::cpa::{simulate_cpa, CpaOptions};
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
