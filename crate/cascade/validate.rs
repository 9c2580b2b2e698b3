//! The checks a cascade's stages pass before any fit: array shapes, input dimensions that
//! chain from stage to stage, and duplicated inputs.

use super::*;

/// Check one stage's arrays; `k` names it in errors.
pub(super) fn validate_stage(k: usize, s: &StageSpec, prev_dims: Option<usize>) -> Result<()> {
    let f = |x: &str| format!("stages[{k}].{x}");
    let n = s.input.len();
    if n < 3 {
        return Err(Error::shape(f("input"), "at least 3 points", format!("{n}")));
    }
    match (&s.data, prev_dims) {
        (StageData::Target(t), None) => {
            if t.len() != n {
                return Err(Error::shape(
                    f("target"),
                    format!("{n} values, one per row of stages[{k}].input"),
                    t.len().to_string(),
                ));
            }
            if let Some(i) = t.iter().position(|v| !v.is_finite()) {
                return Err(Error::field(
                    format!("stages[{k}].target[{i}]"),
                    format!("a finite number (got {})", t[i]),
                ));
            }
        }
        (StageData::Reference(r), Some(d)) => {
            if r.len() != n {
                return Err(Error::shape(
                    f("reference"),
                    format!("{n} rows, one per row of stages[{k}].input"),
                    format!("{} rows", r.len()),
                ));
            }
            if r.dims() != d {
                return Err(Error::shape(
                    f("reference"),
                    format!(
                        "{d} columns, the input dimension of stages[{}] (the stages must chain)",
                        k - 1
                    ),
                    format!("{} columns", r.dims()),
                ));
            }
        }
        (StageData::Target(_), Some(_)) => {
            return Err(Error::field(
                f("reference"),
                "readings of the sensor above (only stage 0 has a target)",
            ))
        }
        (StageData::Reference(_), None) => {
            return Err(Error::field(
                f("target"),
                "the reference values (stage 0 has a target, not a reference)",
            ))
        }
    }
    // Points::new already rejected non-finite inputs, but StageSpec may be built by hand.
    if let Some(i) = s.input.data().iter().position(|v| !v.is_finite()) {
        let d = s.input.dims();
        return Err(Error::field(
            format!("stages[{k}].input[{}][{}]", i / d, i % d),
            "a finite number",
        ));
    }
    check_duplicates(k, s)
}

/// Duplicate input rows whose targets (references) differ make the noise-free part of the
/// model contradictory; reject them with both row numbers.
pub(super) fn check_duplicates(k: usize, s: &StageSpec) -> Result<()> {
    let x = &s.input;
    let mut idx: Vec<usize> = (0..x.len()).collect();
    let cmp_rows = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(p, q)| p.total_cmp(q))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    };
    idx.sort_by(|&a, &b| cmp_rows(x.row(a), x.row(b)));
    for w in idx.windows(2) {
        let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
        if x.row(a) == x.row(b) {
            let differ = match &s.data {
                StageData::Target(t) => t[a] != t[b],
                StageData::Reference(r) => r.row(a) != r.row(b),
            };
            if differ {
                let what =
                    if matches!(s.data, StageData::Target(_)) { "target" } else { "reference" };
                return Err(Error::field(
                    format!("stages[{k}].input[{b}]"),
                    format!("no duplicate of row {a} with a different {what}"),
                ));
            }
        }
    }
    Ok(())
}
