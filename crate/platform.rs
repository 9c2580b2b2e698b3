//! What differs between a native build and the browser, in one place: a monotonic clock for
//! the fit timings and a channel for warnings the caller should see but that belong to no
//! returned report.
//!
//! Natively the clock is `std::time::Instant` and warnings go to stderr; on wasm32 the clock
//! is `performance.now()` of `globalThis` (browsers, workers and Node ≥ 16 all have it;
//! `Date.now()` where it is missing) and warnings go to `console.warn`.

/// Seconds since an arbitrary origin (fixed for the process or page); only differences are
/// meaningful.
pub fn now() -> f64 {
    imp::now()
}

/// Show a warning to whoever runs the program: stderr natively, the JS console on wasm32.
/// For what a caller should notice but no returned report carries (e.g. an old model file
/// read and upgraded on load).
pub fn warn(message: &str) {
    imp::warn(message)
}

#[cfg(not(target_arch = "wasm32"))]
mod imp {
    use std::sync::OnceLock;
    use std::time::Instant;

    static START: OnceLock<Instant> = OnceLock::new();

    pub fn now() -> f64 {
        START.get_or_init(Instant::now).elapsed().as_secs_f64()
    }

    pub fn warn(message: &str) {
        eprintln!("cascal: warning: {message}");
    }
}

#[cfg(target_arch = "wasm32")]
mod imp {
    use wasm_bindgen::{JsCast, JsValue};
    use web_sys::Performance;

    thread_local! {
        /// `globalThis.performance`, looked up once (`None` where the global has none).
        static PERFORMANCE: Option<Performance> =
            js_sys::Reflect::get(&js_sys::global(), &JsValue::from_str("performance"))
                .ok()
                .filter(JsValue::is_object)
                .map(JsCast::unchecked_into);
    }

    pub fn now() -> f64 {
        let ms = PERFORMANCE.with(|p| p.as_ref().map_or_else(js_sys::Date::now, Performance::now));
        ms / 1e3
    }

    pub fn warn(message: &str) {
        web_sys::console::warn_1(&JsValue::from_str(message));
    }
}
