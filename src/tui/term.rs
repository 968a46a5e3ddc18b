//! The terminal edge of `furrow run`: raw mode and the alternate screen (restored on every
//! way out: normal exit, panic, SIGTERM, SIGHUP), one event loop fed by a key reader, the
//! live run and the signal watcher of [`super::signals`], and a redraw only on change, at
//! most `fps` times a second. Without a terminal, [`super::headless`] runs the same live run
//! with progress lines and returns the same [`UiOutcome`].

use std::io::{self, Stdout, Write};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use crossterm::event::{Event as TermEvent, KeyEventKind};
use crossterm::terminal::{EnterAlternateScreen, LeaveAlternateScreen};
use crossterm::{cursor, execute, terminal};
use ratatui::Terminal;
use ratatui::backend::CrosstermBackend;
use std::sync::Arc;
use std::sync::atomic::{AtomicI32, Ordering};

use super::app::{App, UiEvent, Update};
use super::signals::{self, detach_for};
use crate::live::{AfterReplay, LiveOptions, LiveRun};
use crate::mission::Mission;
use crate::sim::journal::Journal;
use crate::sim::{Detach, Report, SimConfig};

/// How to run the UI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UiOptions {
    /// Times real time.
    pub speed: f64,
    /// Redraws per second, at most.
    pub fps: f64,
}

/// How the UI (or a headless run) ended.
#[derive(Debug)]
pub struct UiOutcome {
    pub report: Option<Report>,
    pub journal_error: Option<String>,
    /// The number of the signal that ended it, if one did.
    pub signal: Option<i32>,
}

/// Puts the terminal back as it was: cooked mode, the main screen, a visible cursor.
/// Safe to call more than once and on a terminal that has gone away.
pub fn restore() {
    let _ = terminal::disable_raw_mode();
    let _ = execute!(io::stdout(), LeaveAlternateScreen, cursor::Show);
    let _ = io::stdout().flush();
}

/// Restores the terminal when dropped, whichever way the UI is left.
struct Guard;

impl Drop for Guard {
    fn drop(&mut self) {
        restore();
    }
}

fn enter() -> io::Result<(Guard, Terminal<CrosstermBackend<Stdout>>)> {
    // Restore before a panic message is printed, so it is readable.
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        restore();
        previous(info);
    }));
    terminal::enable_raw_mode()?;
    let guard = Guard;
    execute!(io::stdout(), EnterAlternateScreen, cursor::Hide)?;
    let terminal = Terminal::new(CrosstermBackend::new(io::stdout()))?;
    Ok((guard, terminal))
}

/// Runs `mission` live under the terminal UI until the operator quits (or a signal comes).
pub fn run(
    mission: Mission,
    config: SimConfig,
    journal: Journal,
    options: UiOptions,
) -> io::Result<UiOutcome> {
    let (tx, rx) = mpsc::channel::<UiEvent>();
    // In raw mode Ctrl-C is a key, but SIGINT and SIGQUIT can still come from `kill` or a
    // supervisor: every catchable signal that would end the process stops the robot first.
    let to_ui = tx.clone();
    let caught = Arc::new(AtomicI32::new(0));
    let caught_by_watcher = caught.clone();
    let watcher = signals::watch(move |signal| {
        caught_by_watcher.store(signal, Ordering::SeqCst);
        to_ui.send(UiEvent::Signal(detach_for(signal))).is_ok()
    })?;
    let (guard, mut terminal) = enter()?;
    let to_ui = tx.clone();
    std::thread::spawn(move || {
        loop {
            let event = match crossterm::event::read() {
                Ok(TermEvent::Key(key)) if key.kind != KeyEventKind::Release => UiEvent::Key(key),
                Ok(TermEvent::Resize(..)) => UiEvent::Tick,
                Ok(_) => continue,
                // The terminal is gone; the signal watcher hears the hangup.
                Err(_) => break,
            };
            if to_ui.send(event).is_err() {
                break;
            }
        }
    });
    let mut app = App::for_mission(&mission);
    app.speed = options.speed;
    let live_options =
        LiveOptions { speed: options.speed, fps: options.fps, after_replay: AfterReplay::Pause };
    let to_ui = tx;
    let run = LiveRun::start(mission, config, journal, live_options, move |update| {
        let _ = to_ui.send(UiEvent::Run(update));
    });
    let frame = Duration::from_secs_f64(1.0 / options.fps.clamp(0.5, 120.0));
    let mut dirty = true;
    let mut drawn: Option<Instant> = None;
    let mut finished = None;
    let mut signal = None;
    let mut screen = true;
    loop {
        let due = drawn.map_or(Duration::ZERO, |at| frame.saturating_sub(at.elapsed()));
        if dirty && due.is_zero() && screen {
            // A terminal that went away (a hangup) stops the drawing, not the run.
            screen = terminal.draw(|f| f.render_widget(&app, f.area())).is_ok();
            drawn = Some(Instant::now());
            dirty = false;
        }
        if app.quit && finished.is_some() {
            break;
        }
        // Nothing to draw: block until something happens (a paused UI uses no processor).
        let event = if dirty && screen {
            match rx.recv_timeout(due.max(Duration::from_millis(1))) {
                Ok(event) => event,
                Err(mpsc::RecvTimeoutError::Timeout) => continue,
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
        } else {
            match rx.recv() {
                Ok(event) => event,
                Err(_) => break,
            }
        };
        match &event {
            UiEvent::Run(Update::Finished(f)) => finished = Some(f.journal_error.clone()),
            UiEvent::Signal(why) => {
                signal = Some(caught.load(Ordering::SeqCst));
                if *why == Detach::Hangup {
                    screen = false;
                }
            }
            _ => {}
        }
        for command in app.update(event) {
            run.send(command);
        }
        dirty = true;
    }
    drop(guard);
    watcher.close();
    let report = run.join();
    Ok(UiOutcome { report, journal_error: finished.flatten(), signal })
}
