//! The signals a live run catches, and the one watcher thread both ways of running it use:
//! the terminal UI ([`super::term`]) and the headless run ([`super::headless`]). Each caught
//! signal pauses the robot and journals why the run was left, so the journal resumes it; the
//! process then exits with 128 + the signal's number.

use std::io;

use signal_hook::consts::{SIGHUP, SIGINT, SIGQUIT, SIGTERM};

use crate::sim::Detach;

/// The signals a run catches: each pauses the robot, journals the detach and restores the
/// terminal before furrow exits with 128 + the signal's number.
pub const CAUGHT: [i32; 4] = [SIGHUP, SIGTERM, SIGINT, SIGQUIT];

/// Why a run is left on `signal`: a hangup is the terminal going away; SIGINT is the
/// operator's interrupt (a quit); the others ask furrow to end.
pub fn detach_for(signal: i32) -> Detach {
    match signal {
        SIGHUP => Detach::Hangup,
        SIGINT => Detach::Quit,
        _ => Detach::Terminate,
    }
}

/// A running signal watcher; [`Watcher::close`] ends its thread.
#[derive(Debug)]
pub struct Watcher {
    handle: signal_hook::iterator::Handle,
}

impl Watcher {
    /// Stops watching: the thread ends (if `on_signal` has not ended it already).
    pub fn close(&self) {
        self.handle.close();
    }
}

/// Catches [`CAUGHT`] and hands each signal, on a thread of its own, to `on_signal` until it
/// returns false or the watcher is closed. `Err` if the signals cannot be caught (then they
/// keep their default effect: SIGTERM, for one, ends the process at once).
pub fn watch(mut on_signal: impl FnMut(i32) -> bool + Send + 'static) -> io::Result<Watcher> {
    let mut signals = signal_hook::iterator::Signals::new(CAUGHT)?;
    let handle = signals.handle();
    std::thread::spawn(move || {
        for signal in signals.forever() {
            if !on_signal(signal) {
                break;
            }
        }
    });
    Ok(Watcher { handle })
}
