//! `cascal budget`: a dynamic error budget (Procedure 2, eq. 3.1–3.3) from a JSON spec
//! {freq, plant, controller, sources}; writes JSON, or CSV (freq, |S|, |T|, e_t PSD and each
//! source's e_t PSD).

use super::io::{read_json, write_text};
use cascal::spectra::budget::{error_budget, BudgetSpec};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;

#[derive(Args)]
pub struct BudgetArgs {
    /// JSON spec {freq, plant, controller, sources: [{name, at, psd}]}.
    pub spec: PathBuf,
    /// Output: .json for JSON, anything else CSV.
    #[arg(long, short)]
    pub out: PathBuf,
}

pub fn budget(a: BudgetArgs) -> Result<String, String> {
    let v = read_json(&a.spec)?;
    let spec = BudgetSpec::from_json(&v).map_err(|e| format!("{}: {e}", a.spec.display()))?;
    let r = error_budget(&spec).map_err(|e| format!("{}: {e}", a.spec.display()))?;
    for w in &r.warnings {
        eprintln!("cascal: warning: {w}");
    }
    let text = if a.out.extension().and_then(|x| x.to_str()) == Some("json") {
        let part = |p: &cascal::spectra::budget::ErrorPart| json!({"psd": p.psd, "variance": p.variance, "rms": p.rms});
        let cx = |h: &[rustfft::num_complex::Complex64]| json!({"re": h.iter().map(|c| c.re).collect::<Vec<_>>(), "im": h.iter().map(|c| c.im).collect::<Vec<_>>()});
        serde_json::to_string_pretty(&json!({
            "freq": r.freq, "sensitivity": cx(&r.sensitivity), "complementary": cx(&r.complementary), "processSensitivity": cx(&r.process_sensitivity),
            "contributions": r.contributions.iter().map(|c| json!({"name": c.name, "at": c.at.name(), "psd": c.total.psd, "variance": c.total.variance, "rms": c.total.rms,
                "share": c.share, "rank": c.rank, "performance": part(&c.performance), "knowledge": part(&c.knowledge)})).collect::<Vec<_>>(),
            "total": part(&r.total), "performance": part(&r.performance), "knowledge": part(&r.knowledge), "cumulative": r.cumulative, "ranking": r.ranking, "warnings": r.warnings,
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
    Ok(format!("budget over {} frequencies: e_t RMS {:.4e} (e_p {:.4e}, e_k {:.4e}); largest contributor {top} -> {}", r.freq.len(), r.total.rms, r.performance.rms, r.knowledge.rms, a.out.display()))
}
