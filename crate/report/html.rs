//! The report as one HTML file: inline CSS and SVG figures, no scripts and no requests (a
//! Content-Security-Policy forbids them), laid out to print on A4 (figures kept whole across
//! page breaks). The date is on a line of its own, the only line that differs between runs.

use super::{num, BudgetReport, FileReport, Report, StageReport, SubjectReport};
use std::fmt::Write;

const CSS: &str = "\
body{font:13px/1.45 system-ui,-apple-system,'Segoe UI',sans-serif;color:#111;max-width:60rem;margin:1.5rem auto;padding:0 1rem}\
h1{font-size:1.5rem;margin:0 0 .2rem}h2{font-size:1.15rem;border-bottom:1px solid #bbb;margin:1.6rem 0 .5rem;padding-bottom:.15rem}\
h3{font-size:1rem;margin:1rem 0 .3rem}p{margin:.3rem 0}.meta{color:#555}\
table{border-collapse:collapse;margin:.3rem 0 .6rem;font-size:12px}th,td{border:1px solid #ccc;padding:.15rem .4rem;text-align:left;vertical-align:top}\
th{background:#f2f2f2}td.n{text-align:right;font-variant-numeric:tabular-nums}\
code{font-size:11px;word-break:break-all}.warn{color:#a40000}.pass{color:#006b2e;font-weight:bold}.fail{color:#a40000;font-weight:bold}\
.figs{display:flex;flex-wrap:wrap;gap:.5rem}.figs svg{width:calc(50% - .25rem);min-width:18rem;height:auto}\
figure{margin:.4rem 0;break-inside:avoid}figcaption{font-size:11px;color:#444}\
nav ol{margin:.2rem 0;padding-left:1.4rem}section{break-inside:auto}.stage{break-inside:avoid}\
@media print{body{margin:0;max-width:none;font-size:11px}nav{display:none}h2{break-after:avoid}a{color:inherit;text-decoration:none}}\
@page{size:A4;margin:14mm}";

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn files_section(out: &mut String, files: &[FileReport]) {
    out.push_str("<section id=\"inputs\">\n<h2>Input files</h2>\n");
    if files.is_empty() {
        out.push_str("<p>No measurement files were given; the model files below carry their training data.</p>\n");
    }
    for f in files {
        let _ = writeln!(
            out,
            "<h3>{}</h3>\n<p>{} rows, {} columns, {} bytes. SHA-256 <code>{}</code></p>",
            esc(&f.name),
            f.rows,
            f.columns.len(),
            f.bytes,
            f.sha256
        );
        out.push_str("<table><tr><th>column</th><th>unit</th><th>min</th><th>max</th></tr>\n");
        for c in &f.columns {
            let _ = writeln!(
                out,
                "<tr><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
                esc(&c.name),
                esc(&c.unit),
                num(c.min),
                num(c.max)
            );
        }
        out.push_str("</table>\n");
        for w in &f.warnings {
            let _ = writeln!(out, "<p class=\"warn\">{}</p>", esc(w));
        }
    }
    out.push_str("</section>\n");
}

fn stage_html(out: &mut String, id: &str, s: &StageReport, last: bool) {
    let _ = writeln!(out, "<div class=\"stage\" id=\"{id}\">");
    let _ = writeln!(
        out,
        "<h3>Stage {}{}</h3>",
        s.index,
        if s.index == 0 {
            ": first-stage regression"
        } else if last {
            ": final stage (calibrated reading)"
        } else {
            ""
        }
    );
    out.push_str("<table>\n");
    let row = |out: &mut String, k: &str, v: String| {
        let _ = writeln!(out, "<tr><th>{k}</th><td>{v}</td></tr>");
    };
    row(out, "training rows × inputs", format!("{} × {}", s.rows, s.input_dims));
    row(out, "engine", format!("{} ({})", esc(s.engine.name()), esc(&s.engine_reason)));
    row(out, "kernel", format!("<code>{}</code>", esc(&s.kernel.to_string())));
    row(out, "mean m(x)", format!("<code>{}</code>", esc(&s.mean.to_string())));
    row(out, "noise σ²", num(s.noise_variance));
    row(out, "log marginal likelihood", num(s.log_marginal_likelihood));
    row(out, "jitter", num(s.jitter));
    row(
        out,
        "optimiser",
        match s.optimizer {
            Some([evaluations, starts]) => {
                format!("{evaluations} evaluations over {starts} start(s)")
            }
            None => "hyperparameters kept as given".into(),
        },
    );
    if let Some(seconds) = s.seconds {
        row(out, "fit time (as saved)", format!("{} s", num(seconds)));
    }
    if s.propagated_rank > 0 {
        row(out, "propagated covariance rank", s.propagated_rank.to_string());
    }
    row(
        out,
        "residuals y − f̂(X)",
        format!("RMS {}, max |·| {}", num(s.residual_rms), num(s.residual_max)),
    );
    let quantity = if s.reading_dim.is_some() { "η̂" } else { "f̂" };
    row(
        out,
        &format!("{quantity} over the domain"),
        format!(
            "RMS {}; 99 % band ({}) max half-width {}",
            num(s.eta_rms),
            esc(&s.band),
            num(s.band99_max)
        ),
    );
    row(
        out,
        "cross-validation",
        match s.cross_validation {
            Some((folds, rms)) => format!("{folds}-fold, held-out RMS {}", num(rms)),
            None => "not run".into(),
        },
    );
    if let Some((scale, floor)) = s.calibrated_band {
        row(
            out,
            "calibrated band",
            format!("latent variance × {} + {} (factor², floor)", num(scale * scale), num(floor)),
        );
    }
    out.push_str("</table>\n");
    if let Some(sel) = &s.selection {
        selection_table(out, sel);
    }
    let at_bound: Vec<_> = s.hyperparameters.iter().filter(|h| h.at_bound.is_some()).collect();
    out.push_str("<table><tr><th>hyperparameter</th><th>value</th><th>bounds</th><th></th></tr>\n");
    for h in &s.hyperparameters {
        let note = match (&h.at_bound, h.fixed) {
            (_, true) => "fixed".to_string(),
            (Some(b), _) => format!("<span class=\"warn\">at its {b} bound</span>"),
            (None, false) => String::new(),
        };
        let _ = writeln!(
            out,
            "<tr><td><code>{}</code></td><td class=\"n\">{}</td><td class=\"n\">[{}, {}]</td><td>{note}</td></tr>",
            esc(&h.path),
            num(h.value),
            num(h.bounds[0]),
            num(h.bounds[1])
        );
    }
    out.push_str("</table>\n");
    if !at_bound.is_empty() {
        let _ = writeln!(out, "<p class=\"warn\">{} hyperparameter(s) at a bound: the optimum may lie outside the bounds; widen them or check the data.</p>", at_bound.len());
    }
    for w in &s.warnings {
        let _ = writeln!(out, "<p class=\"warn\">Fit warning: {}</p>", esc(w));
    }
    if !s.figures.is_empty() {
        out.push_str("<figure><div class=\"figs\">\n");
        for f in &s.figures {
            out.push_str(f);
            out.push('\n');
        }
        let caption = match (s.input_dims, s.reading_dim) {
            (1, Some(_)) => "Estimated sensor inaccuracy η̂ = f̂ − reading with its 99 % band over the domain; dots: the measured errors y − reading of the training data. Right: residuals y − f̂(x) at the training inputs.",
            (1, None) => "Posterior mean f̂ with its 99 % band; dots: the training targets. Right: residuals y − f̂(x).",
            (_, Some(_)) => "Estimated sensor inaccuracy η̂ = f̂ − reading over the domain (circles: training inputs, when few) and the half-width of its 99 % band.",
            _ => "Posterior mean f̂ over the domain and the half-width of its 99 % band.",
        };
        let _ = writeln!(out, "</div><figcaption>{caption}</figcaption></figure>");
    }
    out.push_str("</div>\n");
}

fn subject_section(out: &mut String, k: usize, s: &SubjectReport) {
    let _ =
        writeln!(out, "<section id=\"subject-{k}\" class=\"subject\">\n<h2>{}</h2>", esc(&s.name));
    let _ = writeln!(
        out,
        "<p>{}{}, {} stage(s). SHA-256 of the file <code>{}</code></p>",
        esc(&s.format),
        s.propagation
            .as_ref()
            .map_or(String::new(), |p| format!(", propagation <b>{}</b>", esc(p))),
        s.stages.len(),
        s.sha256
    );
    let n = s.stages.len();
    for (j, st) in s.stages.iter().enumerate() {
        stage_html(out, &format!("subject-{k}-stage-{j}"), st, j + 1 == n && n > 1);
    }
    let _ = writeln!(out, "<h3 id=\"subject-{k}-psd\">Uncertainty PSD</h3>");
    match (&s.psd, &s.psd_error) {
        (Some(p), _) => {
            let _ = writeln!(
                out,
                "<figure><div class=\"figs\">{}</div><figcaption>PSD of the calibrated reading's modelling uncertainty (thesis Algorithm 2: exact expectation, one Hann segment, σ² included) along {}, Δx = {}. Total power P_t = {} (RMS {}).</figcaption></figure>",
                p.figure,
                esc(&p.path),
                num(p.dx),
                num(p.total_power),
                num(p.total_power.max(0.0).sqrt())
            );
        }
        (None, e) => {
            let _ = writeln!(
                out,
                "<p class=\"warn\">Not computed: {}</p>",
                esc(e.as_deref().unwrap_or(""))
            );
        }
    }
    let _ = writeln!(out, "<h3 id=\"subject-{k}-correction\">Deployable correction</h3>");
    match (&s.correction, &s.correction_error) {
        (Some(c), _) => {
            let _ = writeln!(
                out,
                "<table><tr><th>form</th><td>{} ({}, {})</td></tr><tr><th>worst-case deviation from the model's mean</th><td>{} (measured {} on {} check points; {} of the correction's range)</td></tr><tr><th>largest 99 % band half-width</th><td>{}</td></tr></table>",
                esc(&c.kind),
                esc(&c.size),
                esc(&c.interpolation),
                num(c.bound),
                num(c.measured),
                c.check_points,
                num(c.relative),
                num(c.band99_max)
            );
        }
        (None, e) => {
            let _ = writeln!(
                out,
                "<p class=\"warn\">No correction exported: {}</p>",
                esc(e.as_deref().unwrap_or(""))
            );
        }
    }
    out.push_str("</section>\n");
}

fn budget_section(out: &mut String, b: &BudgetReport) {
    out.push_str("<section id=\"budget\">\n<h2>Error budget</h2>\n");
    if let Some(r) = &b.requirement {
        let pass = r.get("pass").and_then(|v| v.as_bool()).unwrap_or(false);
        let f = |k: &str| r.get(k).and_then(|v| v.as_f64()).map_or("–".into(), num);
        let unit = r.get("unit").and_then(|v| v.as_str()).unwrap_or("");
        let band = r
            .get("band")
            .and_then(|v| v.as_array())
            .map(|a| a.iter().filter_map(|v| v.as_f64()).map(num).collect::<Vec<_>>().join(" – "))
            .unwrap_or_default();
        let _ = writeln!(
            out,
            "<p>Requirement ({unit}, band {band} Hz): <span class=\"{}\">{}</span>: required {}, achieved {}, margin {}.</p>",
            if pass { "pass" } else { "fail" },
            if pass { "PASS" } else { "FAIL" },
            f("required"),
            f("achieved"),
            f("margin")
        );
    } else {
        out.push_str("<p>No requirement was given: the budget is shown without a verdict.</p>\n");
    }
    let _ = writeln!(
        out,
        "<p>RMS of the total error e_t {}, performance error e_p {}, knowledge error e_k {} (thesis eq. 3.1–3.3).</p>",
        num(b.total_rms),
        num(b.performance_rms),
        num(b.knowledge_rms)
    );
    out.push_str("<table><tr><th>source</th><th>enters at</th><th>RMS in e_t</th><th>share of var(e_t)</th></tr>\n");
    for r in &b.rows {
        let _ = writeln!(
            out,
            "<tr><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{} %</td></tr>",
            esc(&r.name),
            esc(&r.at),
            num(r.rms),
            num(100.0 * r.share)
        );
    }
    out.push_str("</table>\n");
    for w in &b.warnings {
        let _ = writeln!(out, "<p class=\"warn\">{}</p>", esc(w));
    }
    let _ = writeln!(out, "<figure><div class=\"figs\">{}</div><figcaption>Left: PSD of e_t and of its largest sources (dashed). Right: cumulative RMS of e_t.</figcaption></figure>", b.figure);
    out.push_str("</section>\n");
}

/// The report as a self-contained HTML document.
pub fn render_html(r: &Report) -> String {
    let mut out = String::with_capacity(64 * 1024);
    let _ = writeln!(out, "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">");
    out.push_str("<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; style-src 'unsafe-inline'; img-src data:\">\n");
    let _ = writeln!(out, "<meta name=\"generator\" content=\"cascal {}\">", esc(&r.version));
    let _ =
        writeln!(out, "<title>{}</title>\n<style>{CSS}</style>\n</head>\n<body>", esc(&r.title));
    let _ = writeln!(out, "<header id=\"about\">\n<h1>{}</h1>", esc(&r.title));
    let _ = writeln!(
        out,
        "<p class=\"meta\">Made by cascal {}: cascaded Gaussian-process calibration (E. Deniz, MSc thesis, Eindhoven University of Technology, 2023: Algorithm 1, Chapter 3).</p>",
        esc(&r.version)
    );
    let _ = writeln!(out, "<p class=\"meta\" id=\"date\">Date: {}</p>", esc(&r.date));
    out.push_str("</header>\n<nav><ol>\n<li><a href=\"#inputs\">Input files</a></li>\n");
    for (k, s) in r.subjects.iter().enumerate() {
        let _ = writeln!(out, "<li><a href=\"#subject-{k}\">{}</a></li>", esc(&s.name));
    }
    if !r.validation.is_empty() {
        out.push_str("<li><a href=\"#validation\">Validation</a></li>\n");
    }
    if r.budget.is_some() {
        out.push_str("<li><a href=\"#budget\">Error budget</a></li>\n");
    }
    out.push_str("</ol></nav>\n");
    files_section(&mut out, &r.files);
    for (k, s) in r.subjects.iter().enumerate() {
        subject_section(&mut out, k, s);
    }
    if !r.validation.is_empty() {
        out.push_str("<section id=\"validation\">\n<h2>Validation</h2>\n<table><tr><th>check</th><th>of</th><th>points</th><th>RMS of (calibrated − truth)</th><th>99 % band coverage</th></tr>\n");
        for v in &r.validation {
            let _ = writeln!(
                out,
                "<tr><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
                esc(&v.label),
                esc(v.subject.as_deref().unwrap_or("")),
                v.points,
                num(v.rms),
                v.coverage99.map_or("–".into(), |c| format!("{} %", num(100.0 * c)))
            );
        }
        out.push_str("</table>\n</section>\n");
    }
    if let Some(b) = &r.budget {
        budget_section(&mut out, b);
    }
    out.push_str("</body>\n</html>\n");
    out
}

/// What `kernel: "auto"` compared for a stage: one row per candidate and lookup table, the
/// chosen one marked, then the reason.
fn selection_table(out: &mut String, sel: &crate::gp::select::Selection) {
    let _ = writeln!(
        out,
        "<table class=\"selection\"><caption>kernel auto: {} blocked folds</caption><tr><th></th><th>candidate</th><th>query RMS</th><th>CV RMS</th><th>CV coverage 90 % · 99 %</th><th>band factor</th><th>log ML</th><th>s</th></tr>",
        sel.folds
    );
    for (i, c) in sel.candidates.iter().enumerate() {
        let mark = if i == sel.chosen { "✔" } else { "" };
        match &c.error {
            Some(e) => {
                let _ = writeln!(
                    out,
                    "<tr><td>{mark}</td><td>{}</td><td colspan=\"6\">failed: {}</td></tr>",
                    esc(&c.name),
                    esc(e)
                );
            }
            None => {
                let _ = writeln!(
                    out,
                    "<tr><td>{mark}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{:.1} % · {:.1} %</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
                    esc(&c.name),
                    num(c.query_rms),
                    num(c.cv_rms),
                    100.0 * c.cv_coverage90,
                    100.0 * c.cv_coverage99,
                    num(c.band_scale),
                    num(c.log_marginal_likelihood),
                    num(c.seconds)
                );
            }
        }
    }
    for t in &sel.tables {
        let _ = writeln!(
            out,
            "<tr><td></td><td>lookup table ({})</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td colspan=\"4\"></td></tr>",
            esc(&t.interpolation),
            num(t.query_rms),
            num(t.cv_rms)
        );
    }
    let _ = writeln!(out, "</table>\n<p class=\"reason\">{}</p>", esc(&sel.reason));
}
