//! What differs between a native build and the browser, in one place: a monotonic clock for
//! the fit timings, the calendar date of a report, and a channel for warnings the caller should see but that belong to no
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

/// Today's date in UTC as `YYYY-MM-DD` (the system clock natively, `Date.now()` on wasm32).
pub fn today() -> String {
    civil_date(imp::unix_seconds())
}

/// The UTC calendar date `YYYY-MM-DD` of a Unix time in seconds (proleptic Gregorian; days
/// from 1970-01-01 mapped to year, month and day by 400-year eras of 146 097 days).
pub fn civil_date(unix_seconds: f64) -> String {
    let days = (unix_seconds / 86_400.0).floor() as i64 + 719_468; // days since 0000-03-01
    let era = days.div_euclid(146_097);
    let day_of_era = days.rem_euclid(146_097);
    let year_of_era =
        (day_of_era - day_of_era / 1460 + day_of_era / 36_524 - day_of_era / 146_096) / 365;
    let day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    let mp = (5 * day_of_year + 2) / 153; // month from March = 0
    let day = day_of_year - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = year_of_era + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}")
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

    pub fn unix_seconds() -> f64 {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64())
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

    pub fn unix_seconds() -> f64 {
        js_sys::Date::now() / 1e3
    }

    pub fn warn(message: &str) {
        web_sys::console::warn_1(&JsValue::from_str(message));
    }
}

#[cfg(test)]
mod tests {
    use super::civil_date;

    #[test]
    fn civil_dates_of_known_unix_times() {
        assert_eq!(civil_date(0.0), "1970-01-01");
        assert_eq!(civil_date(951_782_400.0), "2000-02-29");
        assert_eq!(civil_date(1_797_595_200.0), "2026-12-18");
        assert_eq!(civil_date(1_797_552_000.0 - 1.0), "2026-12-17");
        assert_eq!(civil_date(-86_400.0), "1969-12-31");
    }
}
