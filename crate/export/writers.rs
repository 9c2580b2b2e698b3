//! Writers of a [`Correction`]: the `cascal.correction` JSON, CSV, and a dependency-free C99
//! header whose `<prefix>_correction` reproduces [`Correction::evaluate`].
//!
//! Doubles are printed with 17 significant digits (`{:.16e}`), which round-trips every f64.

use super::{Correction, CorrectionMean, GridTable, TrigTerms};
use crate::error::{Error, Result};

/// The correction as pretty-printed `cascal.correction` JSON.
pub fn to_json(c: &Correction) -> Result<String> {
    serde_json::to_string_pretty(c)
        .map_err(|e| Error::Numerical { what: format!("the correction as JSON ({e})") })
}

/// A double with round-trip precision.
fn num(v: f64) -> String {
    format!("{v:.16e}")
}

/// `#` comment lines describing the correction (mean, domain, deviation, band).
fn describe(c: &Correction, lead: &str) -> Vec<String> {
    let mean = match c.mean {
        CorrectionMean::Zero => "m(x) = 0".to_string(),
        CorrectionMean::Constant { value } => format!("m(x) = {}", num(value)),
        CorrectionMean::Input { dim } => format!("m(x) = x[{dim}]"),
    };
    let domain: Vec<String> = c
        .domain
        .iter()
        .map(|d| {
            format!("[{}, {}]{}", num(d.lo), num(d.hi), if d.periodic { " periodic" } else { "" })
        })
        .collect();
    let dev = &c.max_deviation;
    vec![
        format!("{lead}{} v{}: kind {}, interpolation {}, {} input dimension(s)", c.format, c.version, c.kind, c.interpolation, c.input_dims),
        format!("{lead}f(x) = m(x) + correction(x), {mean}"),
        format!("{lead}domain {}", domain.join(" x ")),
        format!(
            "{lead}deviation from the model mean: worst case {:.3e} (measured {:.3e} on {} check points{})",
            dev.bound,
            dev.measured,
            dev.check_points,
            dev.stated.map(|s| format!(", stated {s:.3e}")).unwrap_or_default()
        ),
        format!("{lead}99 % band half-width max {:.3e}", c.band99_max),
        format!("{lead}source {} ({} engine, {} stage(s))", c.source.format, c.source.engine, c.source.stages),
    ]
}

/// CSV: trig — one row per term `f_0,…,f_{d−1},a,b` (cycles per input unit); table — one row
/// per node with its coordinates and value (and the cubic coefficients b, c, d of the interval
/// it starts). `#` lines before the header describe the correction.
pub fn to_csv(c: &Correction) -> Result<String> {
    let mut out: Vec<String> = describe(c, "# ");
    let dims = c.input_dims;
    match (&c.terms, &c.table) {
        (Some(t), _) => {
            let mut head: Vec<String> = (0..dims).map(|d| format!("f_{d}")).collect();
            head.extend(["a".into(), "b".into()]);
            out.push(head.join(","));
            for (k, f) in t.frequencies.iter().enumerate() {
                let mut row: Vec<String> = f.iter().map(|v| num(*v)).collect();
                row.push(num(t.cos[k]));
                row.push(num(t.sin[k]));
                out.push(row.join(","));
            }
        }
        (None, Some(t)) => {
            let names: Vec<String> = match &c.input_names {
                Some(n) => n.iter().map(|s| s.replace([',', '\n', '"'], "_")).collect(),
                None => (0..dims).map(|d| format!("x_{d}")).collect(),
            };
            let mut head = names;
            head.push("value".into());
            if t.cubic.is_some() {
                head.extend(["b".into(), "c".into(), "d".into()]);
            }
            out.push(head.join(","));
            let n1 = if dims == 2 { t.nodes[1] } else { 1 };
            for (flat, v) in t.values.iter().enumerate() {
                let idx = if dims == 2 { vec![flat / n1, flat % n1] } else { vec![flat] };
                let mut row: Vec<String> = idx
                    .iter()
                    .enumerate()
                    .map(|(d, &i)| num(t.start[d] + i as f64 * t.step[d]))
                    .collect();
                row.push(num(*v));
                if let Some(cc) = &t.cubic {
                    for a in [&cc.b, &cc.c, &cc.d] {
                        row.push(a.get(flat).map(|v| num(*v)).unwrap_or_default());
                    }
                }
                out.push(row.join(","));
            }
        }
        _ => return Err(Error::field("kind", "a correction with terms or a table")),
    }
    let mut s = out.join("\n");
    s.push('\n');
    Ok(s)
}

/// Whether `p` is a C identifier prefix.
fn check_prefix(p: &str) -> Result<()> {
    let mut chars = p.chars();
    let ok = matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && p.len() <= 40;
    if ok {
        Ok(())
    } else {
        Err(Error::field(
            "prefix",
            format!("a C identifier prefix (letters, digits, _; not starting with a digit; ≤ 40 characters) (got \"{p}\")"),
        ))
    }
}

fn array(name: &str, v: &[f64]) -> String {
    let mut s = format!("static const double {name}[{}] = {{\n", v.len().max(1));
    if v.is_empty() {
        s.push_str("    0.0\n");
    }
    for chunk in v.chunks(4) {
        let items: Vec<String> = chunk.iter().map(|x| num(*x)).collect();
        s.push_str(&format!("    {},\n", items.join(", ")));
    }
    s.push_str("};\n");
    s
}

/// A C99 header (`-Wall -Wextra -Werror -std=c99 -pedantic` clean, `<math.h>` only) with the
/// correction's tables as `static const double` arrays and two evaluation functions,
/// `double <prefix>_correction(const double *x)` and `float <prefix>_correction_f(const float
/// *x)` (single-precision arithmetic on the same tables), returning f̂(x) at the raw reading x
/// (one value per input dimension). `prefix` (default `cascal`) renames every symbol and the
/// include guard.
pub fn to_c_header(c: &Correction, prefix: Option<&str>) -> Result<String> {
    let p = prefix.unwrap_or("cascal");
    check_prefix(p)?;
    let guard = format!("{}_CORRECTION_H", p.to_ascii_uppercase());
    let dims = c.input_dims;
    let mut s = String::new();
    s.push_str(&format!("#ifndef {guard}\n#define {guard}\n\n/*\n"));
    for line in describe(c, " * ") {
        s.push_str(&line.replace("*/", "* /"));
        s.push('\n');
    }
    s.push_str(&format!(
        " *\n * double {p}_correction(const double *x): the calibrated reading at the raw reading x\n * ({dims} value(s)); float {p}_correction_f(const float *x): the same in single precision.\n */\n\n#include <math.h>\n\n#define {}_INPUT_DIMS {dims}\n\n",
        p.to_ascii_uppercase()
    ));
    let (mean_d, mean_f) = c_means(c, dims)?;
    match (&c.terms, &c.table) {
        (Some(t), _) => c_trig(&mut s, p, t, dims, &mean_d, &mean_f)?,
        (None, Some(t)) => c_table(&mut s, p, t, dims, &mean_d, &mean_f)?,
        _ => return Err(Error::field("kind", "a correction with terms or a table")),
    }
    s.push_str(&format!("\n#endif /* {guard} */\n"));
    Ok(s)
}

/// m(x) as a C expression in double and in single precision.
fn c_means(c: &Correction, dims: usize) -> Result<(String, String)> {
    let mean_d = match c.mean {
        CorrectionMean::Zero => "0.0".to_string(),
        CorrectionMean::Constant { value } => num(value),
        CorrectionMean::Input { dim } if dim < dims => format!("x[{dim}]"),
        CorrectionMean::Input { dim } => {
            return Err(Error::field(
                "mean.dim",
                format!("an input dimension below {dims} (got {dim})"),
            ))
        }
    };
    let mean_f = match c.mean {
        CorrectionMean::Zero => "0.0f".to_string(),
        CorrectionMean::Constant { value } => format!("(float){}", num(value)),
        CorrectionMean::Input { dim } => format!("x[{dim}]"),
    };
    Ok((mean_d, mean_f))
}

/// The trigonometric evaluation functions of [`to_c_header`] and their tables.
fn c_trig(
    s: &mut String,
    p: &str,
    t: &TrigTerms,
    dims: usize,
    mean_d: &str,
    mean_f: &str,
) -> Result<()> {
    let k = t.frequencies.len();
    if k == 0
        || t.cos.len() != k
        || t.sin.len() != k
        || t.frequencies.iter().any(|f| f.len() != dims)
    {
        return Err(Error::field(
            "terms",
            "one cos and one sin weight and a frequency per input dimension for every term",
        ));
    }
    let flat: Vec<f64> = t.frequencies.iter().flatten().copied().collect();
    s.push_str(&format!("#define {}_TERMS {k}\n\n", p.to_ascii_uppercase()));
    s.push_str("/* frequencies f[k * dims + d], cycles per input unit */\n");
    s.push_str(&array(&format!("{p}_freq"), &flat));
    s.push_str(&array(&format!("{p}_cos"), &t.cos));
    s.push_str(&array(&format!("{p}_sin"), &t.sin));
    s.push_str(&format!(
        r#"
/* f(x) = m(x) + sum_k cos_k cos(2 pi r_k) + sin_k sin(2 pi r_k), r_k = f_k.x - floor(f_k.x) */
static inline double {p}_correction(const double *x)
{{
    const double two_pi = 6.2831853071795862e+00;
    double s = 0.0;
    int k, d;
    for (k = 0; k < {P}_TERMS; ++k) {{
double phase = 0.0, a;
for (d = 0; d < {P}_INPUT_DIMS; ++d) {{
    phase += {p}_freq[k * {P}_INPUT_DIMS + d] * x[d];
}}
a = two_pi * (phase - floor(phase));
s += {p}_cos[k] * cos(a) + {p}_sin[k] * sin(a);
    }}
    return {mean_d} + s;
}}

static inline float {p}_correction_f(const float *x)
{{
    const float two_pi = 6.28318531f;
    float s = 0.0f;
    int k, d;
    for (k = 0; k < {P}_TERMS; ++k) {{
float phase = 0.0f, a;
for (d = 0; d < {P}_INPUT_DIMS; ++d) {{
    phase += (float){p}_freq[k * {P}_INPUT_DIMS + d] * x[d];
}}
a = two_pi * (phase - floorf(phase));
s += (float){p}_cos[k] * cosf(a) + (float){p}_sin[k] * sinf(a);
    }}
    return {mean_f} + s;
}}
"#,
        P = p.to_ascii_uppercase()
    ));
    Ok(())
}

/// The table evaluation functions of [`to_c_header`]: the cell lookup per dimension (wrap or
/// clamp) and the linear, cubic or bilinear interpolation.
fn c_table(
    s: &mut String,
    p: &str,
    t: &GridTable,
    dims: usize,
    mean_d: &str,
    mean_f: &str,
) -> Result<()> {
    if t.nodes.len() != dims
        || t.nodes.iter().any(|&n| n < 2)
        || t.values.len() != t.nodes.iter().product::<usize>()
    {
        return Err(Error::field("table", "a consistent table"));
    }
    let up = p.to_ascii_uppercase();
    for d in 0..dims {
        s.push_str(&format!(
            "#define {up}_NODES_{d} {}\nstatic const double {p}_start_{d} = {};\nstatic const double {p}_step_{d} = {};\n",
            t.nodes[d],
            num(t.start[d]),
            num(t.step[d])
        ));
    }
    s.push_str("\n/* values f(x) - m(x) at the nodes, row-major (dimension 0 outer) */\n");
    s.push_str(&array(&format!("{p}_values"), &t.values));
    if let Some(cc) = &t.cubic {
        s.push_str("/* cubic: on interval i, v_i + b_i t + c_i t^2 + d_i t^3, t = x - node_i */\n");
        s.push_str(&array(&format!("{p}_b"), &cc.b));
        s.push_str(&array(&format!("{p}_c"), &cc.c));
        s.push_str(&array(&format!("{p}_d"), &cc.d));
    }
    // cell lookup per dimension: wrap (periodic) or clamp
    for d in 0..dims {
        let n = t.nodes[d];
        let body = |ty: &str, fl: &str, fm: &str| {
            if t.periodic[d] {
                format!(
                    "    {ty} u = ({ty})((x - ({ty}){p}_start_{d}) / ({ty}){p}_step_{d});\n    int i;\n    u = {fm}(u, ({ty}){n});\n    if (u < 0) u += ({ty}){n};\n    i = (int){fl}(u);\n    if (i > {n} - 1) i = {n} - 1;\n    if (i < 0) i = 0;\n    *frac = u - ({ty})i;\n    *next = (i + 1) % {n};\n    return i;\n"
                )
            } else {
                format!(
                    "    {ty} u = ({ty})((x - ({ty}){p}_start_{d}) / ({ty}){p}_step_{d});\n    int i;\n    if (!(u > 0)) u = 0;\n    if (u > ({ty})({n} - 1)) u = ({ty})({n} - 1);\n    i = (int){fl}(u);\n    if (i > {n} - 2) i = {n} - 2;\n    *frac = u - ({ty})i;\n    *next = i + 1;\n    return i;\n"
                )
            }
        };
        s.push_str(&format!(
            "\nstatic inline int {p}_cell_{d}(double x, int *next, double *frac)\n{{\n{}}}\n",
            body("double", "floor", "fmod")
        ));
        s.push_str(&format!(
            "\nstatic inline int {p}_cell_{d}_f(float x, int *next, float *frac)\n{{\n{}}}\n",
            body("float", "floorf", "fmodf")
        ));
    }
    let eval = |ty: &str, sfx: &str, cast: &str, mean: &str| -> String {
        if dims == 1 {
            let interp = if t.cubic.is_some() {
                format!("    {ty} tt = s * {cast}{p}_step_0;\n    return {mean} + ({cast}{p}_values[i] + tt * ({cast}{p}_b[i] + tt * ({cast}{p}_c[i] + tt * {cast}{p}_d[i])));\n")
            } else {
                format!("    return {mean} + ({cast}{p}_values[i] + s * ({cast}{p}_values[j] - {cast}{p}_values[i]));\n")
            };
            format!("    int j;\n    {ty} s;\n    int i = {p}_cell_0{sfx}(x[0], &j, &s);\n{interp}")
        } else {
            let n1 = t.nodes[1];
            format!(
                "    int i1, j1;\n    {ty} s, t;\n    int i0 = {p}_cell_0{sfx}(x[0], &i1, &s);\n    int j0 = {p}_cell_1{sfx}(x[1], &j1, &t);\n    {ty} v00 = {cast}{p}_values[i0 * {n1} + j0], v01 = {cast}{p}_values[i0 * {n1} + j1];\n    {ty} v10 = {cast}{p}_values[i1 * {n1} + j0], v11 = {cast}{p}_values[i1 * {n1} + j1];\n    return {mean} + ((1 - s) * ((1 - t) * v00 + t * v01) + s * ((1 - t) * v10 + t * v11));\n"
            )
        }
    };
    s.push_str(&format!(
        "\nstatic inline double {p}_correction(const double *x)\n{{\n{}}}\n",
        eval("double", "", "", mean_d)
    ));
    s.push_str(&format!(
        "\nstatic inline float {p}_correction_f(const float *x)\n{{\n{}}}\n",
        eval("float", "_f", "(float)", mean_f)
    ));
    Ok(())
}
