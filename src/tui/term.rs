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
use crate::session::Session;
use crate::sim::{Detach, Report};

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

/// Runs `session` live under the terminal UI until the operator quits (or a signal comes).
/// A real robot's run starts only when the operator answers the question before its first
/// motion; until then nothing is sent to it but the link's stops.
pub fn run(session: Session, options: UiOptions) -> io::Result<UiOutcome> {
    let (tx, rx) = mpsc::channel::<UiEvent>();
    // In raw mode Ctrl-C is a key, but SIGINT and SIGQUIT can still come from `kill` or a
    // supervisor: every catchable signal that would end the process stops the robot first.
    let caught = Arc::new(AtomicI32::new(0));
    let caught_by_watcher = caught.clone();
    let to_ui = tx.clone();
    let watcher = signals::watch(move |signal| {
        caught_by_watcher.store(signal, Ordering::SeqCst);
        to_ui.send(UiEvent::Signal(detach_for(signal))).is_ok()
    })?;
    let (guard, mut terminal) = enter()?;
    read_keys(tx.clone());
    let mut ui = Ui::new(session, options, tx);
    ui.run(&mut terminal, &rx, &caught);
    drop(guard);
    watcher.close();
    Ok(ui.outcome())
}

/// Sends the terminal's keys (and resizes, as ticks) to the UI, on a thread of their own,
/// until the terminal or the UI is gone.
fn read_keys(to_ui: mpsc::Sender<UiEvent>) {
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
}

/// The UI's loop state: the app, the run (or the session waiting for the operator's go),
/// and when it last drew.
struct Ui {
    app: App,
    /// Started at once on the simulator; on a real robot when the operator says go.
    waiting: Option<Session>,
    run: Option<LiveRun>,
    to_ui: mpsc::Sender<UiEvent>,
    live_options: LiveOptions,
    frame: Duration,
    /// Something changed since the last frame; when that was drawn.
    dirty: bool,
    drawn: Option<Instant>,
    /// When a waiting real robot was last sent a stop.
    rested: Option<Instant>,
    /// The run's end (its journal error, if any), and the signal that ended the UI.
    finished: Option<Option<String>>,
    signal: Option<i32>,
    /// The terminal is there to draw on (a hangup takes it away, not the run).
    screen: bool,
}

impl Ui {
    fn new(session: Session, options: UiOptions, to_ui: mpsc::Sender<UiEvent>) -> Ui {
        let mut app = App::for_mission(session.mission());
        app.speed = options.speed;
        if let Some(name) = session.drive().robot_name() {
            app = app.on_robot(name);
            app.continuing = session.drive().continues();
        }
        let live_options = LiveOptions {
            speed: options.speed,
            fps: options.fps,
            after_replay: AfterReplay::Pause,
        };
        Ui {
            app,
            waiting: Some(session),
            run: None,
            to_ui,
            live_options,
            frame: Duration::from_secs_f64(1.0 / options.fps.clamp(0.5, 120.0)),
            dirty: true,
            drawn: None,
            rested: None,
            finished: None,
            signal: None,
            screen: true,
        }
    }

    /// The loop: draw when due, start the run when it may, keep a waiting robot at rest,
    /// and hand each event to the app, its commands to the run; until the operator quits
    /// a run that is over.
    fn run(
        &mut self,
        terminal: &mut Terminal<CrosstermBackend<Stdout>>,
        rx: &mpsc::Receiver<UiEvent>,
        caught: &AtomicI32,
    ) {
        loop {
            let due = self.draw_if_due(terminal);
            self.start_if_go();
            // Finished, never started, or its thread gone (a panic: its vehicle was
            // dropped, so a real robot's last command was a stop).
            let over =
                self.finished.is_some() || self.run.as_ref().is_none_or(LiveRun::is_finished);
            if self.app.quit && over {
                break;
            }
            self.rest_waiting_robot();
            let event = match self.next_event(rx, due) {
                Next::Event(event) => event,
                Next::Again => continue,
                Next::Gone => break,
            };
            self.take(event, caught);
        }
    }

    /// Draws if something changed and a frame is due; how long until one is.
    fn draw_if_due(&mut self, terminal: &mut Terminal<CrosstermBackend<Stdout>>) -> Duration {
        let due = self.drawn.map_or(Duration::ZERO, |at| self.frame.saturating_sub(at.elapsed()));
        if self.dirty && due.is_zero() && self.screen {
            // A terminal that went away (a hangup) stops the drawing, not the run.
            self.screen = terminal.draw(|f| f.render_widget(&self.app, f.area())).is_ok();
            self.drawn = Some(Instant::now());
            self.dirty = false;
        }
        due
    }

    /// Starts the waiting run: at once on the simulator, on a real robot at the go.
    fn start_if_go(&mut self) {
        if self.run.is_some() || !(self.app.go || self.app.real_robot.is_none()) {
            return;
        }
        let Some(session) = self.waiting.take() else { return };
        let to_ui = self.to_ui.clone();
        self.run = Some(session.start(mpsc::channel(), self.live_options, move |update| {
            let _ = to_ui.send(UiEvent::Run(update));
        }));
    }

    /// A real robot not yet started: its link and localisation as they are now, for the
    /// operator deciding whether to start it, and a stop now and then (never faster than 5
    /// a second, whatever the keys), which keeps the command link's state honest and the
    /// robot at rest.
    fn rest_waiting_robot(&mut self) {
        let Some(vehicle) = self.waiting.as_mut().and_then(|s| s.drive_mut().vehicle_mut()) else {
            return;
        };
        if self.rested.is_none_or(|at: Instant| at.elapsed() >= Duration::from_millis(200)) {
            vehicle.rest();
            self.rested = Some(Instant::now());
        }
        let link = vehicle.link();
        self.dirty |= link != self.app.snapshot.link;
        self.app.snapshot.link = link;
    }

    /// The next event; with nothing to draw it blocks until something happens (a paused UI
    /// uses no processor), a waiting robot's panel is refreshed twice a second.
    fn next_event(&self, rx: &mpsc::Receiver<UiEvent>, due: Duration) -> Next {
        let wait = if self.waiting.is_some() && self.app.real_robot.is_some() {
            Some(Duration::from_millis(500))
        } else if self.dirty && self.screen {
            Some(due.max(Duration::from_millis(1)))
        } else {
            None
        };
        match wait {
            Some(wait) => match rx.recv_timeout(wait) {
                Ok(event) => Next::Event(event),
                Err(mpsc::RecvTimeoutError::Timeout) => Next::Again,
                Err(mpsc::RecvTimeoutError::Disconnected) => Next::Gone,
            },
            None => rx.recv().map_or(Next::Gone, Next::Event),
        }
    }

    /// Hands `event` to the app and its commands to the run.
    fn take(&mut self, event: UiEvent, caught: &AtomicI32) {
        match &event {
            UiEvent::Run(Update::Finished(f)) => self.finished = Some(f.journal_error.clone()),
            UiEvent::Signal(why) => {
                self.signal = Some(caught.load(Ordering::SeqCst));
                if *why == Detach::Hangup {
                    self.screen = false;
                }
            }
            _ => {}
        }
        for command in self.app.update(event) {
            if let Some(run) = &self.run {
                run.send(command);
            }
        }
        self.dirty = true;
    }

    /// How the UI ended.
    fn outcome(self) -> UiOutcome {
        let started = self.run.is_some();
        let report = self.run.and_then(LiveRun::join);
        UiOutcome { report, started, journal_error: self.finished.flatten(), signal: self.signal }
    }
}

/// What the loop does next.
enum Next {
    Event(UiEvent),
    /// Nothing came in time: round the loop again.
    Again,
    /// Every sender is gone.
    Gone,
}
