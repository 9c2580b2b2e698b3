//! The platform's monotonic clock, in one place. Natively `std::time::Instant`; on wasm32 the
//! core has no clock of its own (it knows nothing of JS), so the binding layer installs one
//! (`performance.now()`) with [`set_clock`] before it runs a fit (until then [`now`] is 0 and
//! timings read 0).

use std::sync::OnceLock;

static CLOCK: OnceLock<fn() -> f64> = OnceLock::new();

/// Install the clock [`now`] uses where the platform has none (wasm32); the first one wins.
pub fn set_clock(clock: fn() -> f64) {
    let _ = CLOCK.set(clock);
}

/// Seconds since an arbitrary origin; only differences are meaningful.
pub fn now() -> f64 {
    if let Some(clock) = CLOCK.get() {
        return clock();
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        static START: OnceLock<std::time::Instant> = OnceLock::new();
        START.get_or_init(std::time::Instant::now).elapsed().as_secs_f64()
    }
    #[cfg(target_arch = "wasm32")]
    {
        0.0
    }
}
