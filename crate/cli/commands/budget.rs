//! `cascal budget`: a dynamic error budget (Procedure 2, eq. 3.1–3.3) from a JSON spec
//! {freq, plant, controller, sources, requirement?}; writes JSON, or CSV (freq, |S|, |T|, e_t
//! PSD and each source's e_t PSD). With a requirement (Procedure 2 step 4) the summary says
//! pass or fail, the margin, and per source its share of the allowed variance and the factor
//! by which it alone would have to shrink (step 5: what to improve).

use super::io::{read_json, write_text};
use cascal::spectra::budget::{error_budget, BudgetSpec};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `cascal budget`.
#[derive(Args)]
pub struct BudgetArgs {
    /// JSON spec {freq, plant, controller, sources: [{name, at, psd}], requirement?: {rms |
    /// variance | psdMask: {freq, psd}, band?}}.
    pub spec: PathBuf,
    /// Output: .json for JSON, anything else CSV.
    #[arg(long, short)]
    pub out: PathBuf,
}

/// Run the budget; returns the summary printed on stdout.
pub fn budget(a: BudgetArgs) -> Result<String, String> {
    let v = read_json(&a.spec)?;
    let spec = BudgetSpec::from_json(&v).map_err(|e| format!("{}: {e}", a.spec.display()))?;
    let r = error_budget(&spec).map_err(|e| format!("{}: {e}", a.spec.display()))?;
    for w in &r.warnings {
        eprintln!("cascal: warning: {w}");
    }
    let text = if a.out.extension().and_then(|x| x.to_str()) == Some("json") {
        let part = |p: &cascal::spectra::budget::ErrorPart| json!({"psd": p.psd, "variance": p.variance, "rms": p.rms});
        let cx = |h: &[cascal::spectra::Complex64]| json!({"re": h.iter().map(|c| c.re).collect::<Vec<_>>(), "im": h.iter().map(|c| c.im).collect::<Vec<_>>()});
        serde_json::to_string_pretty(&json!({
            "freq": r.freq, "sensitivity": cx(&r.sensitivity), "complementary": cx(&r.complementary), "processSensitivity": cx(&r.process_sensitivity),
            "contributions": r.contributions.iter().map(|c| json!({"name": c.name, "at": c.at.name(), "psd": c.total.psd, "variance": c.total.variance, "rms": c.total.rms,
                "share": c.share, "rank": c.rank, "performance": part(&c.performance), "knowledge": part(&c.knowledge)})).collect::<Vec<_>>(),
            "total": part(&r.total), "performance": part(&r.performance), "knowledge": part(&r.knowledge), "cumulative": r.cumulative, "ranking": r.ranking,
            "requirement": r.requirement, "warnings": r.warnings,
        }))
        .map_err(|e| e.to_string())?
    } else {
        let mut s = String::from("freq,abs_S,abs_T,e_t_psd,e_t_cumulative");
        for c in &r.contributions {
            s.push_str(&format!(",{}", c.name.replace(',', ";")));
        }
        s.push('\n');
        for k in 0..r.freq.len() {
            s.push_str(&format!(
                "{},{},{},{},{}",
                r.freq[k],
                r.sensitivity[k].norm(),
                r.complementary[k].norm(),
                r.total.psd[k],
                r.cumulative[k]
            ));
            for c in &r.contributions {
                s.push_str(&format!(",{}", c.total.psd[k]));
            }
            s.push('\n');
        }
        s
    };
    write_text(&a.out, &text)?;
    let top = r
        .contributions
        .iter()
        .find(|c| c.rank == 1)
        .map(|c| format!("{} ({:.1} %)", c.name, 100.0 * c.share))
        .unwrap_or_default();
    let mut out = format!("budget over {} frequencies: e_t RMS {:.4e} (e_p {:.4e}, e_k {:.4e}); largest contributor {top} -> {}", r.freq.len(), r.total.rms, r.performance.rms, r.knowledge.rms, a.out.display());
    if let Some(q) = &r.requirement {
        out.push_str(&requirement_lines(q));
    }
    Ok(out)
}

/// The verdict as text: PASS/FAIL, margin in the requirement's unit, then per source its
/// share and shrink factor.
fn requirement_lines(q: &cascal::spectra::budget::RequirementResult) -> String {
    let what = match q.unit.as_str() {
        "rms" => "rms",
        "variance" => "variance",
        _ => "PSD mask",
    };
    let mut s = format!(
        "\nrequirement ({what}, band {:.4e}..{:.4e} Hz): {} — required {:.4e}, achieved {:.4e}, margin {:.4e}",
        q.band[0],
        q.band[1],
        if q.pass { "PASS" } else { "FAIL" },
        q.required,
        q.achieved,
        q.margin
    );
    if let Some(f) = q.worst_frequency {
        s.push_str(&format!(" (worst at {f:.4e} Hz)"));
    }
    for src in &q.sources {
        let shrink = match src.shrink {
            Some(f) if f <= 1.0 => format!("within its share (headroom ×{:.3})", 1.0 / f),
            Some(f) => format!("must shrink ×{f:.3}"),
            None if src.share == 0.0 => "no power in the band".to_string(),
            None => "shrinking it alone cannot pass".to_string(),
        };
        s.push_str(&format!(
            "\n  {}: {:.1} % of the allowed variance; {shrink}",
            src.name,
            100.0 * src.share
        ));
    }
    s
}
