//! The platform's wall clock, in one place. Natively the system clock; on wasm32 the core has
//! no clock of its own (it knows nothing of JS), so the binding layer installs one with
//! [`set_clock`] (until then [`now`] is 0 and timings read 0).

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
        use std::time::{SystemTime, UNIX_EPOCH};
        SystemTime::now().duration_since(UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
    }
    #[cfg(target_arch = "wasm32")]
    {
        0.0
    }
}
