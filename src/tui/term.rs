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
use crate::live::{AfterReplay, Begin, Driving, LiveOptions, LiveRun};
use crate::mission::Mission;
use crate::sim::journal::Journal;
use crate::sim::{Detach, Report, SimConfig, Vehicle};

/// What a run drives.
pub enum Drive {
    /// The simulated robot, at the mission's start.
    Simulator,
    /// A real robot (named for the operator), from where `begin` says: the UI asks before
    /// its first motion, and a headless run needs the caller's explicit go.
    Robot { name: String, vehicle: Box<dyn Vehicle + Send>, begin: Begin },
}

impl std::fmt::Debug for Drive {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Drive::Simulator => write!(f, "Simulator"),
            Drive::Robot { name, .. } => write!(f, "Robot({name})"),
        }
    }
}

impl Drive {
    /// Starts `mission` live on what this drives.
    pub(super) fn start(
        self,
        mission: Mission,
        config: SimConfig,
        journal: Journal,
        options: LiveOptions,
        watch: impl FnMut(crate::live::Update) + Send + 'static,
    ) -> LiveRun {
        let channel = mpsc::channel();
        match self {
            Drive::Simulator => {
                LiveRun::start_on(channel, mission, config, journal, options, watch)
            }
            Drive::Robot { vehicle, begin, .. } => {
                let driving = Driving { vehicle, begin };
                LiveRun::start_driving(channel, mission, config, journal, options, driving, watch)
            }
        }
    }
}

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
    /// `None`: the run panicked, or a real robot's run was never started (`started`).
    pub report: Option<Report>,
    /// The run was started (a real robot's only once the operator said go).
    pub started: bool,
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

/// Runs `mission` live on `drive` under the terminal UI until the operator quits (or a
/// signal comes). A real robot's run starts only when the operator answers the question
/// before its first motion; until then nothing is sent to it but the link's stops.
pub fn run(
    mission: Mission,
    config: SimConfig,
    journal: Journal,
    options: UiOptions,
    drive: Drive,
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
    if let Drive::Robot { name, begin, .. } = &drive {
        app = app.on_robot(name);
        app.continuing = matches!(begin, Begin::After { .. });
    }
    let live_options =
        LiveOptions { speed: options.speed, fps: options.fps, after_replay: AfterReplay::Pause };
    let to_ui = tx;
    // Started at once on the simulator; on a real robot when the operator says go.
    let mut waiting = Some((drive, mission, config, journal));
    let mut run: Option<LiveRun> = None;
    let mut rested: Option<Instant> = None;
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
        if run.is_none()
            && (app.go || app.real_robot.is_none())
            && let Some((drive, mission, config, journal)) = waiting.take()
        {
            let to_ui = to_ui.clone();
            run = Some(drive.start(mission, config, journal, live_options, move |update| {
                let _ = to_ui.send(UiEvent::Run(update));
            }));
        }
        // Finished, never started, or its thread gone (a panic: its vehicle was dropped, so a
        // real robot's last command was a stop).
        let over = finished.is_some() || run.as_ref().is_none_or(LiveRun::is_finished);
        if app.quit && over {
            break;
        }
        // A real robot not yet started: its link and localisation as they are now, for the
        // operator deciding whether to start it (refreshed twice a second, or on each key).
        if let Some((Drive::Robot { vehicle, .. }, ..)) = &mut waiting {
            // A stop now and then (never faster than 5 a second, whatever the keys) keeps the
            // command link's state honest, and the robot at rest.
            if rested.is_none_or(|at: Instant| at.elapsed() >= Duration::from_millis(200)) {
                vehicle.rest();
                rested = Some(Instant::now());
            }
            let link = vehicle.link();
            dirty |= link != app.snapshot.link;
            app.snapshot.link = link;
        }
        // Nothing to draw: block until something happens (a paused UI uses no processor).
        let event = if waiting.is_some() && app.real_robot.is_some() {
            match rx.recv_timeout(Duration::from_millis(500)) {
                Ok(event) => event,
                Err(mpsc::RecvTimeoutError::Timeout) => continue,
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
        } else if dirty && screen {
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
            if let Some(run) = &run {
                run.send(command);
            }
        }
        dirty = true;
    }
    drop(guard);
    watcher.close();
    let started = run.is_some();
    let report = run.and_then(LiveRun::join);
    Ok(UiOutcome { report, started, journal_error: finished.flatten(), signal })
}
