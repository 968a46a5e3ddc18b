//! The App's tests: keys, snapshots and replans through [`App::update`](super::App::update).

use super::*;
use crossterm::event::{KeyCode, KeyModifiers};

fn key(code: KeyCode) -> UiEvent {
    UiEvent::Key(KeyEvent::from(code))
}

fn snapshot(paused: bool) -> UiEvent {
    UiEvent::Run(Update::Snapshot(Box::new(Snapshot { paused, ..Snapshot::default() })))
}

#[test]
fn pause_resume_and_quit_with_confirmation() {
    let mut app = App::new("m", "f", "astar");
    assert_eq!(app.update(key(KeyCode::Char(' '))), vec![RunCommand::Pause]);
    assert_eq!(app.state, RunState::Paused);
    // A snapshot from before the run took the pause does not undo it on the screen.
    app.update(snapshot(false));
    assert_eq!(app.state, RunState::Paused);
    app.update(snapshot(true));
    assert_eq!(app.pause_sent, None);
    assert_eq!(app.update(key(KeyCode::Char(' '))), vec![RunCommand::Resume]);
    assert!(app.update(key(KeyCode::Char('q'))).is_empty());
    assert_eq!(app.overlay, Overlay::ConfirmQuit);
    assert!(!app.quit);
    app.update(key(KeyCode::Esc));
    assert_eq!(app.overlay, Overlay::None);
    app.update(key(KeyCode::Char('q')));
    let quit = vec![RunCommand::Pause, RunCommand::Detach(Detach::Quit)];
    assert_eq!(app.update(key(KeyCode::Char('y'))), quit);
    assert_eq!(app.overlay, Overlay::None, "no question while the robot brakes");
    assert!(app.quit);
}

#[test]
fn a_run_that_starts_paused_shows_paused() {
    let mut app = App::new("m", "f", "astar");
    app.update(snapshot(true));
    assert_eq!(app.state, RunState::Paused);
    assert_eq!(app.update(key(KeyCode::Char(' '))), vec![RunCommand::Resume]);
}

#[test]
fn signals_detach_the_run() {
    let mut app = App::new("m", "f", "astar");
    let commands = app.update(UiEvent::Signal(Detach::Hangup));
    assert_eq!(commands, vec![RunCommand::Pause, RunCommand::Detach(Detach::Hangup)]);
    assert!(app.quit);
}

#[test]
fn speed_zoom_pan_and_views() {
    let mut app = App::new("m", "f", "astar");
    app.map.rows = 16;
    app.map.row_length_m = 80.0;
    assert_eq!(app.update(key(KeyCode::Char('+'))), vec![RunCommand::SetSpeed(2.0)]);
    assert_eq!(app.update(key(KeyCode::Char('-'))), vec![RunCommand::SetSpeed(1.0)]);
    assert_eq!(app.view, View::Follow);
    app.update(key(KeyCode::Char('f')));
    assert_eq!(app.view, View::Whole);
    assert_eq!(app.centre(), (8.0, 40.0));
    app.update(key(KeyCode::Left));
    assert_eq!(app.view, View::Free { x: 6.0, y: 40.0 });
    app.update(key(KeyCode::Char('z')));
    assert_eq!(app.zoom, 2.0);
    app.update(key(KeyCode::Char('k')));
    assert_eq!(app.view, View::Free { x: 6.0, y: 45.0 });
    app.update(key(KeyCode::Char('f')));
    assert_eq!(app.view, View::Follow);
    let ctrl_c = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
    assert_eq!(action_for(ctrl_c, Overlay::None), Some(Action::Quit));
}

#[test]
fn the_log_scrolls_and_stays_put_while_scrolled() {
    let mut app = App::new("m", "f", "astar");
    for i in 0..20 {
        app.update(UiEvent::Run(Update::Log(f64::from(i), format!("line {i}"))));
    }
    app.update(key(KeyCode::PageUp));
    assert_eq!(app.log_back, 5);
    app.update(UiEvent::Run(Update::Log(20.0, "new".into())));
    assert_eq!(app.log_back, 6);
    app.update(key(KeyCode::PageDown));
    app.update(key(KeyCode::PageDown));
    assert_eq!(app.log_back, 0);
}

fn candidate(length_m: f64) -> Candidate {
    Candidate {
        current: "astar".into(),
        planner: "hybrid-astar".into(),
        samples: 7,
        current_planned: 7,
        planned: 7,
        current_m: 601.0,
        current_eta_s: 1313.0,
        length_m,
        eta_s: 1313.0 + (length_m - 601.0),
        ..Candidate::default()
    }
}

fn with_candidate(c: Candidate) -> UiEvent {
    UiEvent::Run(Update::Snapshot(Box::new(Snapshot {
        planner: "astar".into(),
        candidate: Some(Box::new(c)),
        ..Snapshot::default()
    })))
}

fn last_log(app: &App) -> &str {
    app.log.last().map_or("", |(_, t)| t.as_str())
}

#[test]
fn replan_with_p_is_shown_first_and_applied_on_the_second_press() {
    let mut app = App::new("m", "f", "astar");
    assert_eq!(app.update(key(KeyCode::Char('p'))), vec![RunCommand::PreviewReplan]);
    assert_eq!(app.overlay, Overlay::Replan);
    assert!(last_log(&app).starts_with("key p: replan preview"), "{:?}", app.log);
    // A second quick press, before the candidate came: logged, not sent.
    assert!(app.update(key(KeyCode::Char('p'))).is_empty());
    assert_eq!(last_log(&app), "key p ignored: the replan candidate is still being planned");
    app.update(with_candidate(candidate(640.0)));
    assert!(matches!(app.replan, ReplanStep::Shown(_)));
    assert_eq!(
        last_log(&app),
        "replan candidate: hybrid-astar 640 m against astar 601 m (+6%, ETA +39 s); p applies it, Esc keeps astar"
    );
    assert_eq!(app.update(key(KeyCode::Char('p'))), vec![RunCommand::ReplanNextPlanner]);
    assert_eq!(app.overlay, Overlay::None);
    // Until the run has replanned, another p is refused with a line.
    assert!(app.update(key(KeyCode::Char('p'))).is_empty());
    assert_eq!(last_log(&app), "key p ignored: the replan with hybrid-astar is under way");
    app.update(UiEvent::Run(Update::Snapshot(Box::new(Snapshot {
        replans: 1,
        ..Snapshot::default()
    }))));
    assert_eq!(app.replan, ReplanStep::Idle);
}

#[test]
fn replan_with_p_refuses_a_much_longer_plan_unless_confirmed() {
    // astar -> hybrid-astar at 1,272 m against 601 m: p does not apply it, y does.
    let mut app = App::new("m", "f", "astar");
    app.update(key(KeyCode::Char('p')));
    app.update(with_candidate(candidate(1272.0)));
    assert!(app.update(key(KeyCode::Char('p'))).is_empty());
    assert!(last_log(&app).contains("112% longer"), "{}", last_log(&app));
    assert!(app.update(key(KeyCode::Enter)).is_empty());
    assert_eq!(app.overlay, Overlay::Replan);
    assert_eq!(app.update(key(KeyCode::Char('y'))), vec![RunCommand::ReplanNextPlanner]);
    // Esc keeps the plan: nothing is sent.
    let mut app = App::new("m", "f", "astar");
    app.update(key(KeyCode::Char('p')));
    app.update(with_candidate(candidate(1272.0)));
    assert!(app.update(key(KeyCode::Esc)).is_empty());
    assert_eq!((app.overlay, &app.replan), (Overlay::None, &ReplanStep::Idle));
    assert_eq!(last_log(&app), "key Esc: the replan candidate was not applied; astar stays");
    // A candidate that comes after Esc is not shown.
    app.update(with_candidate(candidate(640.0)));
    assert_eq!(app.replan, ReplanStep::Idle);
}

#[test]
fn replan_candidates_go_stale_when_the_run_moves_on() {
    let mut app = App::new("m", "f", "astar");
    app.update(key(KeyCode::Char('p')));
    app.update(with_candidate(candidate(640.0)));
    app.update(UiEvent::Run(Update::Snapshot(Box::new(Snapshot {
        samples_skipped: 1,
        ..Snapshot::default()
    }))));
    assert_eq!(app.replan, ReplanStep::Idle);
    assert!(last_log(&app).starts_with("replan candidate dropped: a sample finished"));
    assert!(app.update(key(KeyCode::Char('p'))).contains(&RunCommand::PreviewReplan));
}

#[test]
fn keys_that_do_nothing_say_so() {
    let mut app = App::new("m", "f", "astar");
    app.update(key(KeyCode::Char('w')));
    assert_eq!(last_log(&app), "key w ignored: no such key (? lists them)");
    app.zoom = 1.0;
    app.update(key(KeyCode::Char('Z')));
    assert_eq!(last_log(&app), "key Z ignored: the zoom is at its limit, 1x");
    app.state = RunState::Done;
    assert!(app.update(key(KeyCode::Char('n'))).is_empty());
    assert_eq!(last_log(&app), "key n ignored: the run has ended (done)");
    // View keys: one line for a run of them.
    let before = app.log.len();
    app.update(key(KeyCode::Char('z')));
    app.update(key(KeyCode::Char('z')));
    app.update(key(KeyCode::Left));
    assert_eq!(app.log.len(), before + 1);
    assert!(last_log(&app).starts_with("key Left: map centred at lane"), "{}", last_log(&app));
}

#[test]
fn e_toggles_the_full_height_log() {
    let mut app = App::new("m", "f", "astar");
    app.update(key(KeyCode::Char('e')));
    assert!(app.log_full);
    app.update(key(KeyCode::Char('e')));
    assert!(!app.log_full);
}
