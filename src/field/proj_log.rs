//! Every PROJ object furrow makes is made here, so that PROJ's own log never reaches the
//! terminal. PROJ prints what goes wrong (`proj_create: crs not found`) on stderr from
//! inside the call, before the caller sees an error, and the `proj` crate has no hook for
//! it; so furrow gives PROJ's default context a log function once, before any object is
//! made (each new context copies the default's), and that function keeps the messages of
//! the thread that caused them. A failed call's error is then PROJ's own words, in
//! furrow's typed errors, instead of a stray stderr line and "Unknown error (code 4096)".
//!
//! Architecture invariant: the only `unsafe` code of furrow is the hook below (one FFI
//! call, one callback); `tests/architecture.rs` checks that nothing else makes a PROJ
//! object.

use std::cell::RefCell;

use proj::Proj;

/// At most this many of PROJ's messages are kept per thread (a failed call logs one or
/// two); older ones are dropped.
const KEPT: usize = 8;

thread_local! {
    static LOG: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
}

#[allow(unsafe_code)]
mod hook {
    use std::ffi::{CStr, c_char, c_int, c_void};

    /// PROJ's log function: keeps the message for the thread's next error. It must not
    /// unwind into C, so nothing here can panic (`try_with`, `try_borrow_mut`).
    unsafe extern "C" fn keep(_app_data: *mut c_void, _level: c_int, message: *const c_char) {
        if message.is_null() {
            return;
        }
        // SAFETY: PROJ passes a NUL-terminated string that lives for the call.
        let text = unsafe { CStr::from_ptr(message) }.to_string_lossy().into_owned();
        let _ = super::LOG.try_with(|log| {
            if let Ok(mut log) = log.try_borrow_mut() {
                if log.len() == super::KEPT {
                    log.remove(0);
                }
                log.push(text);
            }
        });
    }

    /// Sets the log function of PROJ's default context, once, before the first object.
    pub(super) fn install() {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            // SAFETY: a null context is PROJ's default context; `keep` is a valid `extern
            // "C"` function for the whole program, and ignores the null app data. `Once`
            // makes this happen before any thread makes a PROJ context (every one is made
            // through this module), so no context is copied while it changes.
            unsafe {
                proj_sys::proj_log_func(std::ptr::null_mut(), std::ptr::null_mut(), Some(keep))
            }
        });
    }
}

/// PROJ's messages since the last call here, in one line: `crs not found`.
fn taken() -> Option<String> {
    let messages = LOG.with(|log| std::mem::take(&mut *log.borrow_mut()));
    let words: Vec<String> = messages
        .iter()
        .map(|m| {
            let m = m.trim();
            // `proj_create: crs not found`: the function's name says nothing to a person.
            m.split_once(": ").filter(|(f, _)| f.starts_with("proj_")).map_or(m, |(_, w)| w)
        })
        .filter(|m| !m.is_empty())
        .map(str::to_string)
        .collect();
    (!words.is_empty()).then(|| words.join("; "))
}

/// What PROJ said when a call failed: its logged words (`crs not found`), else the `proj`
/// crate's. It reads as those words alone, as the messages that quote it always have.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct ProjSaid(pub String);

/// The error of a failed call: PROJ's logged words, else the crate's.
fn error(e: impl std::fmt::Display) -> ProjSaid {
    ProjSaid(taken().unwrap_or_else(|| e.to_string()))
}

/// `Proj::new`: a CRS or an operation from its definition (`EPSG:32615`, WKT, PROJ string).
pub fn new(definition: &str) -> Result<Proj, ProjSaid> {
    hook::install();
    taken();
    Proj::new(definition).map_err(error)
}

/// `Proj::new_known_crs`: the transform `from` -> `to`, (x, y) in (longitude, latitude) and
/// (easting, northing) order whatever the CRSs' axis order.
pub fn between(from: &str, to: &str) -> Result<Proj, ProjSaid> {
    hook::install();
    taken();
    Proj::new_known_crs(from, to, None).map_err(error)
}

/// `proj.convert(point)`, with PROJ's words when it fails.
pub fn convert(proj: &Proj, point: (f64, f64)) -> Result<(f64, f64), ProjSaid> {
    taken();
    proj.convert(point).map_err(error)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proj_s_log_becomes_the_error_and_is_not_printed() {
        // PROJ would print `proj_create: crs not found` on stderr; here it is the error.
        let ProjSaid(e) = new("EPSG:99999999").expect_err("no such CRS");
        assert!(e.contains("crs not found"), "{e}");
        assert!(!e.contains("proj_create"), "{e}");
        let ProjSaid(e) = between("EPSG:4326", "EPSG:99999999").expect_err("no such CRS");
        assert!(e.contains("crs not found"), "{e}");
        // A later success does not carry the earlier words.
        assert!(new("EPSG:32615").is_ok());
        assert_eq!(taken(), None);
    }
}
