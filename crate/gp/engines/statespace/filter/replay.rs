//! The filter's mean recursions replayed on other residuals at the same θ from a recorded
//! tape of transitions and gains.

use super::predict::{add_block_apply, apply_a};
use super::Data;
use crate::gp::engines::statespace::sde::{Discrete, Model};

/// One step's transition A and its θ-derivatives ∂A (block-local, as [`Discrete`]).
#[derive(Clone, Debug, Default)]
pub(crate) struct Transition {
    a: Vec<Vec<f64>>,
    da: Vec<Option<Vec<f64>>>,
}

/// What the filter's mean recursions need to run again on other residuals at the same θ
/// ([`replay`]): per step its transition (pooled while Δt repeats), per observation its gain
/// record K, ∂K, S, ∂S (pooled in the steady state). The covariance recursion, the costly
/// part on non-uniform inputs, is then not repeated per residual.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tape {
    d: usize,
    nth: usize,
    transitions: Vec<Transition>,
    /// Per distinct input: its transition's index in `transitions`, or in `flat` for one-block
    /// models with d ≤ 3 (`u32::MAX` for the first input).
    steps: Vec<u32>,
    /// Per observation: its gain record's index.
    observations: Vec<u32>,
    /// Gain records of `d + nth·d + 1 + nth` values each.
    gains: Vec<f64>,
    /// One-block models with H = e₁ and d ≤ 3: the transitions (instead of `transitions`) as
    /// A then every ∂A_j (zeros where θ_j leaves A alone), d² values each, for [`replay`]'s
    /// unrolled loop.
    flat: Vec<f64>,
    /// Per θ_j: whether it leaves every transition in `flat` alone (a variance or the noise),
    /// so the replay skips its ∂A_j m term.
    a_free: Vec<bool>,
}

impl Tape {
    /// An empty tape for a model of d states and nth θ-sensitivities.
    pub(super) fn new(d: usize, nth: usize) -> Tape {
        Tape { d, nth, ..Tape::default() }
    }
    /// Record the transition index of the next input (`u32::MAX` for the first).
    pub(super) fn push_step(&mut self, transition: u32) {
        self.steps.push(transition);
    }
    /// Record the gain record index of the next observation.
    pub(super) fn push_observation(&mut self, gain: u32) {
        self.observations.push(gain);
    }
    /// Record the step's transition (`flat`: in `flat`, as A then every ∂A_j, for a
    /// one-block model with H = e₁ and d ≤ 3; else in `transitions`); its index.
    pub(super) fn record_transition(&mut self, disc: &Discrete, flat: bool) -> u32 {
        let (d2, nth) = (self.d * self.d, self.nth);
        if !flat {
            let index = self.transitions.len() as u32;
            self.transitions.push(Transition { a: disc.a.clone(), da: disc.da.clone() });
            return index;
        }
        let index = (self.flat.len() / ((1 + nth) * d2)) as u32;
        self.flat.extend_from_slice(&disc.a[0]);
        self.a_free.resize(nth, true);
        for j in 0..nth {
            match disc.da.get(j).and_then(|x| x.as_ref()) {
                Some(da) => {
                    self.flat.extend_from_slice(da);
                    self.a_free[j] = false;
                }
                None => self.flat.extend(std::iter::repeat_n(0.0, d2)),
            }
        }
        index
    }
    /// Record an observation's gains K = u/S, ∂K = ∂u/S − u ∂S/S², S and ∂S; its index.
    pub(super) fn record_gain(&mut self, u: &[f64], du: &[f64], s: f64, ds: &[f64]) -> u32 {
        let (d, nth) = (self.d, self.nth);
        self.observations.push(self.gain_count() as u32);
        self.gains.extend(u.iter().map(|x| x / s));
        for j in 0..nth {
            self.gains.extend((0..d).map(|a| du[j * d + a] / s - u[a] * ds[j] / (s * s)));
        }
        self.gains.push(s);
        self.gains.extend_from_slice(&ds[..nth]);
        self.observations[self.observations.len() - 1]
    }
    fn record_len(&self) -> usize {
        self.d + self.nth * self.d + 1 + self.nth
    }
    fn gain_count(&self) -> usize {
        self.gains.len() / self.record_len()
    }
    /// Σ log S_i and, per θ, Σ ∂S_i/S_i over the observations: log|B| and tr(B⁻¹ ∂B).
    pub(crate) fn log_det(&self) -> (f64, Vec<f64>) {
        let (d, len) = (self.d, self.record_len());
        let mut ld = 0.0;
        let mut g = vec![0.0; self.nth];
        for &o in &self.observations {
            let rec = &self.gains[o as usize * len..(o as usize + 1) * len];
            let s = rec[d + self.nth * d];
            ld += s.ln();
            for j in 0..self.nth {
                g[j] += rec[d + self.nth * d + 1 + j] / s;
            }
        }
        (ld, g)
    }
}

/// What [`replay`] writes besides its sums, for its C residuals: the whitened innovations
/// (row-major, N observations × C, as the residuals), and the filtered state means (d per
/// input as [`Store::m`](super::Store::m), residual by residual: residual c's at c·steps·d).
#[derive(Default)]
pub(crate) struct ReplayOut<'a> {
    pub innovations: Option<&'a mut [f64]>,
    pub filtered: Option<&'a mut [f64]>,
}

/// What [`replay`] sums: per residual Σ v_i²/S_i, and the gradient over all of them.
pub(crate) struct Replayed {
    pub quad: Vec<f64>,
    pub grad: Vec<f64>,
}

/// The filter's mean recursions on C residuals at once with the gains of `tape`: `residuals`
/// is row-major, N observations (sorted like `data`) × `width` = C, so one pass reads the
/// tape once and every observation's C values together. Per residual Σ v_i²/S_i and, when
/// the tape has sensitivities and `grad`, the gradient of −½ Σ_c r_cᵀB⁻¹r_c (without the
/// log-determinant term); whitened innovations and filtered means into `out`.
pub(crate) fn replay(
    model: &Model,
    data: &Data,
    tape: &Tape,
    residuals: &[f64],
    width: usize,
    grad: bool,
    out: ReplayOut<'_>,
) -> Replayed {
    if width == 0 {
        return Replayed { quad: Vec::new(), grad: vec![0.0; if grad { tape.nth } else { 0 }] };
    }
    let plain = model.blocks.len() == 1 && model.h == [0] && !tape.flat.is_empty();
    match model.d {
        1 if plain => replay_fixed::<1>(data, tape, residuals, width, grad, out),
        2 if plain => replay_fixed::<2>(data, tape, residuals, width, grad, out),
        3 if plain => replay_fixed::<3>(data, tape, residuals, width, grad, out),
        _ => replay_blocks(model, data, tape, residuals, width, grad, out),
    }
}

/// [`replay`] for a one-block model with H = e₁ and d = D ≤ 3, from the flat transitions:
/// the residuals in groups of 4 (then 2, then 1), each group's state in fixed-size arrays that
/// the compiler keeps in registers and vectorises across the group.
fn replay_fixed<const D: usize>(
    data: &Data,
    tape: &Tape,
    residuals: &[f64],
    width: usize,
    grad: bool,
    out: ReplayOut<'_>,
) -> Replayed {
    let ReplayOut { mut innovations, mut filtered } = out;
    let nth = if grad { tape.nth } else { 0 };
    let mut quad = vec![0.0; width];
    let mut g = vec![0.0; nth];
    let mut first = 0;
    while first < width {
        let group = Group {
            data,
            tape,
            residuals,
            width,
            first,
            nth,
            quad: &mut quad,
            g: &mut g,
            innovations: innovations.as_deref_mut(),
            filtered: filtered.as_deref_mut(),
        };
        first += match width - first {
            1 => group.run::<D, 1>(),
            2 | 3 => group.run::<D, 2>(),
            _ => group.run::<D, 4>(),
        };
    }
    Replayed { quad, grad: g }
}

/// One group of residuals of [`replay_fixed`], from column `first` of the row-major
/// `residuals` (`width` columns).
struct Group<'a> {
    data: &'a Data,
    tape: &'a Tape,
    residuals: &'a [f64],
    width: usize,
    first: usize,
    nth: usize,
    quad: &'a mut [f64],
    g: &'a mut [f64],
    innovations: Option<&'a mut [f64]>,
    filtered: Option<&'a mut [f64]>,
}

impl Group<'_> {
    /// Runs residuals first..first + B; returns B.
    fn run<const D: usize, const B: usize>(self) -> usize {
        let Group {
            data,
            tape,
            residuals,
            width,
            first,
            nth,
            quad,
            g,
            mut innovations,
            mut filtered,
        } = self;
        let steps = data.times.len();
        let len = tape.record_len();
        let stride = (1 + tape.nth) * D * D;
        let moves: Vec<bool> =
            (0..nth).map(|j| !tape.a_free.get(j).copied().unwrap_or(false)).collect();
        // state means m[a][b] and sensitivities dm[j][a][b] of residual first + b
        let mut m = [[0.0; B]; D];
        let mut dm = vec![[[0.0; B]; D]; nth];
        let mut q = [0.0; B];
        for k in 0..steps {
            let t = tape.steps[k];
            if t != u32::MAX {
                let tr = &tape.flat[t as usize * stride..(t as usize + 1) * stride];
                let mut mp = [[0.0; B]; D];
                for i in 0..D {
                    for l in 0..D {
                        let ail = tr[i * D + l];
                        for b in 0..B {
                            mp[i][b] += ail * m[l][b];
                        }
                    }
                }
                for (j, dmj) in dm.iter_mut().enumerate() {
                    let mut x = [[0.0; B]; D];
                    for i in 0..D {
                        for l in 0..D {
                            let ail = tr[i * D + l];
                            for b in 0..B {
                                x[i][b] += ail * dmj[l][b];
                            }
                        }
                    }
                    if moves[j] {
                        let da = &tr[(1 + j) * D * D..(2 + j) * D * D];
                        for i in 0..D {
                            for l in 0..D {
                                let dail = da[i * D + l];
                                for b in 0..B {
                                    x[i][b] += dail * m[l][b];
                                }
                            }
                        }
                    }
                    *dmj = x;
                }
                m = mp;
            }
            for i in data.starts[k]..data.starts[k + 1] {
                let o = tape.observations[i] as usize;
                let rec = &tape.gains[o * len..(o + 1) * len];
                let s = rec[D + tape.nth * D];
                let inv_s = 1.0 / s;
                let row = &residuals[i * width + first..i * width + first + B];
                let mut v = [0.0; B];
                for b in 0..B {
                    v[b] = row[b] - m[0][b];
                    q[b] += v[b] * v[b] * inv_s;
                }
                if let Some(e) = innovations.as_deref_mut() {
                    let w = 1.0 / s.sqrt();
                    for b in 0..B {
                        e[i * width + first + b] = v[b] * w;
                    }
                }
                for (j, dmj) in dm.iter_mut().enumerate() {
                    // dv = −∂m₀: the gradient of −½ v²/S and the gain's update of ∂m
                    let half_ds = 0.5 * rec[D + tape.nth * D + 1 + j] * inv_s * inv_s;
                    let d0 = dmj[0];
                    let mut gj = 0.0;
                    for b in 0..B {
                        gj += v[b] * d0[b] * inv_s + half_ds * v[b] * v[b];
                    }
                    g[j] += gj;
                    let dk = &rec[D + j * D..D + (j + 1) * D];
                    for a in 0..D {
                        for b in 0..B {
                            dmj[a][b] += dk[a] * v[b] - rec[a] * d0[b];
                        }
                    }
                }
                for a in 0..D {
                    for b in 0..B {
                        m[a][b] += rec[a] * v[b];
                    }
                }
            }
            if let Some(f) = filtered.as_deref_mut() {
                for b in 0..B {
                    for a in 0..D {
                        f[((first + b) * steps + k) * D + a] = m[a][b];
                    }
                }
            }
        }
        quad[first..first + B].copy_from_slice(&q);
        B
    }
}

/// [`replay`] for any block structure, one residual after the other.
fn replay_blocks(
    model: &Model,
    data: &Data,
    tape: &Tape,
    residuals: &[f64],
    width: usize,
    grad: bool,
    out: ReplayOut<'_>,
) -> Replayed {
    let ReplayOut { mut innovations, mut filtered } = out;
    let (n, per) = (data.r.len(), data.times.len() * model.d);
    let nth = if grad { tape.nth } else { 0 };
    let mut quad = Vec::with_capacity(width);
    let mut g = vec![0.0; nth];
    let mut e = innovations.as_ref().map(|_| vec![0.0; n]);
    for c in 0..width {
        let r: Vec<f64> = residuals.iter().skip(c).step_by(width).copied().collect();
        let f = filtered.as_deref_mut().map(|f| &mut f[c * per..(c + 1) * per]);
        quad.push(replay_blocks_one(model, data, tape, &r, nth, &mut g, e.as_deref_mut(), f));
        if let (Some(out), Some(e)) = (innovations.as_deref_mut(), &e) {
            for (o, &v) in out.iter_mut().skip(c).step_by(width).zip(e) {
                *o = v;
            }
        }
    }
    Replayed { quad, grad: g }
}

/// One residual of [`replay_blocks`]: returns Σ v_i²/S_i and adds its gradient to `g`.
#[allow(clippy::too_many_arguments)]
fn replay_blocks_one(
    model: &Model,
    data: &Data,
    tape: &Tape,
    r: &[f64],
    nth: usize,
    g: &mut [f64],
    mut innovations: Option<&mut [f64]>,
    mut filtered: Option<&mut [f64]>,
) -> f64 {
    let d = model.d;
    let len = tape.record_len();
    let h = &model.h;
    let mut m = vec![0.0; d];
    let mut m_old = vec![0.0; d];
    let mut dm = vec![0.0; nth * d];
    let mut tmp = vec![0.0; d];
    let mut quad = 0.0;
    for k in 0..data.times.len() {
        let t = tape.steps[k];
        if t != u32::MAX {
            let tr = &tape.transitions[t as usize];
            m_old.copy_from_slice(&m);
            apply_a(model, &tr.a, &m_old, &mut m);
            for j in 0..nth {
                let dmj = &mut dm[j * d..(j + 1) * d];
                tmp.copy_from_slice(dmj);
                apply_a(model, &tr.a, &tmp, dmj);
                if let Some(da) = tr.da.get(j).and_then(|x| x.as_ref()) {
                    let b = &model.blocks[model.derivs[j].block];
                    add_block_apply(da, b.offset, b.size, &m_old, dmj);
                }
            }
        }
        for i in data.starts[k]..data.starts[k + 1] {
            let o = tape.observations[i] as usize;
            let rec = &tape.gains[o * len..(o + 1) * len];
            let (kg, rest) = rec.split_at(d);
            let (dk, rest) = rest.split_at(tape.nth * d);
            let s = rest[0];
            let ds = &rest[1..];
            let v = r[i] - h.iter().map(|&c| m[c]).sum::<f64>();
            quad += v * v / s;
            if let Some(e) = innovations.as_deref_mut() {
                e[i] = v / s.sqrt();
            }
            for j in 0..nth {
                let dmj = &mut dm[j * d..(j + 1) * d];
                let dv = -h.iter().map(|&c| dmj[c]).sum::<f64>();
                g[j] += -v * dv / s + 0.5 * v * v * ds[j] / (s * s);
                for a in 0..d {
                    dmj[a] += dk[j * d + a] * v + kg[a] * dv;
                }
            }
            for a in 0..d {
                m[a] += kg[a] * v;
            }
        }
        if let Some(f) = filtered.as_deref_mut() {
            f[k * d..(k + 1) * d].copy_from_slice(&m);
        }
    }
    quad
}
