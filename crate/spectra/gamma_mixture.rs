//! The spectrum of the rational quadratic kernel as a Gamma scale mixture of SE spectra.
//!
//! With r² = Σ_d τ_d²/ℓ_d² over q active dimensions, (1 + r²/(2α))^(−α) = E[exp(−λr²/2)] for
//! a precision λ ~ Gamma(shape α, rate α) (the Laplace transform of the Gamma law). Each
//! exp(−λr²/2) is an SE kernel with lengthscales ℓ_d/√λ, whose spectrum (eq. 3.25 per
//! dimension) is Π_d ℓ_d (2π/λ)^{q/2} exp(−2π²ρ²/λ), ρ² = Σ_d ℓ_d²ξ_d². Hence
//!
//!   S₀(ξ) = σ² Π_d ℓ_d (2π)^{q/2} M(α, q, b),   M = E[λ^{−q/2} e^{−b/λ}],   b = 2π²ρ²,
//!
//! and in closed form M = 2 α^α/Γ(α) (b/α)^{ν/2} K_ν(2√(αb)) with ν = α − q/2 (the
//! integral ∫ λ^{ν−1} e^{−αλ−b/λ} dλ = 2 (b/α)^{ν/2} K_ν(2√(αb))). At b = 0,
//! M = α^{q/2} Γ(α − q/2)/Γ(α) for α > q/2 and +∞ for α ≤ q/2 (k(τ) then decays as
//! |τ|^{−2α}, too slowly to be integrable).
//!
//! [`rq_mixture`] evaluates the mixture integral itself, in u = ln λ:
//! M = α^α/Γ(α) ∫ exp(E(u)) du with E(u) = αu − αe^u − (q/2)u − b e^{−u}, which is strictly
//! concave (E'' = −αe^u − b e^{−u}) with its mode at the positive root y = e^{u*} of
//! αy² − νy − b = 0. The integrand is entire in u and decays doubly exponentially on both
//! sides, so the trapezoidal rule on an infinite grid through u* converges geometrically in
//! 1/h; the step is half the width 1/√(|E''(u*)| + 50) (the error is still below rounding at
//! 0.8 of it, and 1e−4 at 1.5 of it), and the sum stops on each side once
//! exp(E − E(u*)) < e^{−45} (E is concave, so the integrand only shrinks from there on).
//! The normaliser is α^α/Γ(α) = exp(α + ½ln(α/2π) − μ(α)) with Binet's μ(α) = lnΓ(α) −
//! (α − ½)ln α + α − ½ln 2π; its e^α joins αu − αe^u into α(1 + u − e^u) = −α(expm1(u) − u),
//! so nothing of order α ln α is formed and cancels. The result holds ~1e−13 relative
//! (rounding of E(u*) grows with |E(u*)| ≈ 2√(αb) at high frequencies); tests/it/spectra.rs
//! checks it against the K_{n+½} closed forms and by Fourier inversion.

use std::f64::consts::PI;

/// E[λ^{−q/2} exp(−b/λ)] for λ ~ Gamma(shape `alpha`, rate `alpha`), `q` > 0, `b` ≥ 0 (module
/// docs): the unit-variance RQ spectrum over q dimensions is Π_d ℓ_d (2π)^{q/2} times this at
/// b = 2π² Σ_d ℓ_d²ξ_d². +∞ at b = 0 when α ≤ q/2.
pub fn rq_mixture(alpha: f64, q: f64, b: f64) -> f64 {
    debug_assert!(alpha > 0.0 && q > 0.0 && b >= 0.0);
    let nu = alpha - q / 2.0;
    if b == 0.0 {
        if nu <= 0.0 {
            return f64::INFINITY;
        }
        // α^{q/2} Γ(ν)/Γ(α) through Binet's function: ln = (ν − ½) ln(ν/α) + q/2 + μ(ν) − μ(α).
        return ((nu - 0.5) * (-q / (2.0 * alpha)).ln_1p() + q / 2.0 + binet(nu) - binet(alpha))
            .exp();
    }
    // the mode y = e^{u*}: the positive root of αy² − νy − b = 0, in the form without cancellation
    let disc = (nu * nu + 4.0 * alpha * b).sqrt();
    let y = if nu >= 0.0 { (nu + disc) / (2.0 * alpha) } else { 2.0 * b / (disc - nu) };
    let u0 = y.ln();
    let e = |u: f64| -alpha * (u.exp_m1() - u) - q / 2.0 * u - b * (-u).exp();
    let e0 = e(u0);
    // α^α/Γ(α)·e^{αu − αe^u} = exp(½ln(α/2π) − μ(α))·e^{α(1 + u − e^u)}; e(u) is the latter exponent
    let ln_peak = e0 + 0.5 * (alpha / (2.0 * PI)).ln() - binet(alpha);
    let h = 0.5 / (alpha * y + b / y + 50.0).sqrt();
    if ln_peak < -800.0 {
        // M ≤ e^{ln_peak}·√(2π/|E''(u*)|)·(1 + ε) underflows; steps this fine would also be
        // below the resolution of u* itself
        return 0.0;
    }
    let mut sum = 1.0;
    for dir in [1.0, -1.0] {
        // E is strictly concave and → −∞ on both sides, so each loop ends; the cap only
        // guards against a NaN argument.
        for k in 1..10_000_000u32 {
            let d = e(u0 + dir * k as f64 * h) - e0;
            if !(d >= -45.0) {
                break;
            }
            sum += d.exp();
        }
    }
    ln_peak.exp() * h * sum
}

/// Binet's function μ(x) = lnΓ(x) − (x − ½) ln x + x − ½ ln 2π for x > 0: the Stirling series
/// (seven terms, < 1e−17 for x ≥ 10) after Γ(x) = Γ(x + n)/(x(x + 1)…(x + n − 1)).
fn binet(x: f64) -> f64 {
    let mut z = x;
    let mut prod = 1.0;
    while z < 10.0 {
        prod *= z;
        z += 1.0;
    }
    let w = 1.0 / z;
    let w2 = w * w;
    let series = w
        * (1.0 / 12.0
            - w2 * (1.0 / 360.0
                - w2 * (1.0 / 1260.0
                    - w2 * (1.0 / 1680.0
                        - w2 * (1.0 / 1188.0 - w2 * (691.0 / 360_360.0 - w2 / 156.0))))));
    if z == x {
        return series;
    }
    // μ(x) = μ(z) + (z − ½) ln z − (z − x) − ln Π − (x − ½) ln x
    series + (z - 0.5) * z.ln() - (z - x) - prod.ln() - (x - 0.5) * x.ln()
}
