//! `furrow run` without the terminal UI (`--headless`, or no terminal): the same live run,
//! its log as progress lines, and the same [`UiOutcome`] as [`super::term::run`]. SIGHUP,
//! SIGTERM and SIGINT (Ctrl-C) pause the robot and leave the run, as in the UI, through the
//! one watcher of [`super::signals`]. It prints nothing itself: the caller gets each line.
//!
//! The operator's commands come as lines on standard input: `pause`, `resume`, `skip`,
//! `replan` and `quit` (a script, or a person over SSH, answers a fault's pause this way).
//! An input that ends (none, `/dev/null`) sends nothing more: a run paused for a fault then
//! waits, the robot at rest, until a signal leaves it.

use std::io;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use super::signals::{self, Watcher, detach_for};
use super::term::{UiOptions, UiOutcome};
use crate::live::{AfterReplay, LiveOptions, LiveRun, RunCommand, Update};
use crate::session::Session;
use crate::sim::Detach;
use crate::units::duration;

/// A headless run, started: [`Headless::finish`] follows it to its end.
#[derive(Debug)]
pub struct Headless {
    run: LiveRun,
    updates: Receiver<Update>,
    /// None if the signals could not be caught.
    watcher: Option<Watcher>,
    /// The signal that left the run, once one has.
    caught: Arc<Mutex<Option<i32>>>,
}

/// Starts `session` live, going on at once after a resumed journal's replay (there is no
/// operator to resume it), and the signal watcher. The `Err` says the signals cannot be
/// caught: the run goes on without them, and the caller says so (before any progress line).
pub fn start(session: Session, options: UiOptions) -> (Headless, io::Result<()>) {
    let (tx, updates) = std::sync::mpsc::channel();
    let options =
        LiveOptions { speed: options.speed, fps: options.fps, after_replay: AfterReplay::Go };
    let to_log = tx.clone();
    let run = session.start(std::sync::mpsc::channel(), options, move |update| {
        // Snapshots are for the UI.
        if !matches!(update, Update::Snapshot(_)) {
            let _ = tx.send(update);
        }
    });
    let from_stdin = run.commands();
    std::thread::spawn(move || {
        // Bytes, not text: a line that is not UTF-8 is answered, never the reader's end.
        for line in io::BufRead::split(io::stdin().lock(), b'\n') {
            let Ok(bytes) = line else { break };
            let line = String::from_utf8_lossy(&bytes);
            let command = match line.trim() {
                "" => continue,
                "pause" => RunCommand::Pause,
                "resume" => RunCommand::Resume,
                "skip" => RunCommand::SkipSample,
                "replan" => RunCommand::ReplanNextPlanner,
                "fit" => RunCommand::FitBudget,
                "quit" => RunCommand::Detach(Detach::Quit),
                other => {
                    let shown: String = other.chars().take(40).collect();
                    let text = format!(
                        "input `{}` is no command (pause, resume, skip, replan, fit, quit)",
                        shown.escape_debug()
                    );
                    let _ = to_log.send(Update::Log(0.0, text));
                    continue;
                }
            };
            // A quit brakes first, as in the UI, so the journal holds where the robot stopped.
            if command == RunCommand::Detach(Detach::Quit) {
                let _ = from_stdin.send(RunCommand::Pause);
            }
            if from_stdin.send(command).is_err() {
                break;
            }
        }
    });
    let caught = Arc::new(Mutex::new(None));
    let commands = run.commands();
    let caught_by_watcher = caught.clone();
    // The first signal leaves the run; the watcher's work is then done.
    let watched = signals::watch(move |signal| {
        if let Ok(mut c) = caught_by_watcher.lock() {
            *c = Some(signal);
        }
        let _ = commands.send(RunCommand::Pause);
        let _ = commands.send(RunCommand::Detach(detach_for(signal)));
        false
    });
    let (watcher, watching) = match watched {
        Ok(watcher) => (Some(watcher), Ok(())),
        Err(e) => (None, Err(e)),
    };
    (Headless { run, updates, watcher, caught }, watching)
}

impl Headless {
    /// Follows the run to its end, handing `on_line` each log line as `[TIME] TEXT`; routine
    /// progress lines at most once a second, so a long run's output stays readable.
    pub fn finish(self, mut on_line: impl FnMut(&str)) -> UiOutcome {
        let Headless { run, updates, watcher, caught } = self;
        let mut last_line = Instant::now();
        let mut journal_error = None;
        // Until the run's end: its last update, or its thread's end (a panic) once nothing
        // more is queued; the input's reader holds a sender, so the channel stays open.
        loop {
            let update = match updates.recv_timeout(std::time::Duration::from_millis(200)) {
                Ok(update) => update,
                Err(RecvTimeoutError::Timeout) if run.is_finished() => break,
                Err(RecvTimeoutError::Timeout) => continue,
                Err(RecvTimeoutError::Disconnected) => break,
            };
            let line = match update {
                Update::Progress(..) if last_line.elapsed().as_secs_f64() < 1.0 => None,
                Update::Log(t, text) | Update::Progress(t, text) => Some((t, text)),
                Update::Finished(finished) => {
                    journal_error = finished.journal_error;
                    // The last update (the input's reader may hold the channel open).
                    break;
                }
                Update::Snapshot(_) => None,
            };
            if let Some((t, text)) = line {
                on_line(&format!("[{}] {text}", duration(t)));
                last_line = Instant::now();
            }
        }
        if let Some(watcher) = watcher {
            watcher.close();
        }
        let report = run.join();
        let signal = caught.lock().ok().and_then(|c| *c);
        UiOutcome { report, started: true, journal_error, signal }
    }
}
