//! Whole frames of the terminal UI, drawn with ratatui's TestBackend (snapshots).

use crossterm::event::{KeyCode, KeyEvent};
use furrow::control::Pose2;
use furrow::tui::{App, Snapshot, UiEvent};
use ratatui::Terminal;
use ratatui::backend::TestBackend;

fn app() -> App {
    let mut app = App::new("nitrate-v6", "iowa-corn", "astar");
    app.update(UiEvent::Update(Box::new(Snapshot {
        time_s: 754.0,
        eta_s: Some(880.0),
        pose: Some(Pose2 { x_m: 8.74, y_m: 45.2, yaw_rad: std::f64::consts::FRAC_PI_2 }),
        lane: 12,
        lanes: 49,
        row_length_m: 180.0,
        heading_up: true,
        phase: Some("follow lane 12 from 0 m to 45.2 m, forward".into()),
        controller: Some("MPC"),
        target: Some("row 12 at 45.2 m \"plot-101\"".into()),
        action: Some([0, 0]),
        next_phases: vec![
            "sample row 12 at 45.2 m".into(),
            "switch at the bottom row end to lane 13".into(),
        ],
        samples_done: 1,
        samples_total: 9,
        plans: 2,
        plans_ok: 2,
        plan_us_last: 0.8,
        plan_us_mean: 0.7,
        plan_us_max: 0.9,
        planned_m: 669.0,
        driven_m: 61.2,
        remaining_m: 608.0,
        cross_track_m: 0.004,
        cross_track_max_m: 0.012,
        min_clearance_m: Some(0.19),
    })));
    app
}

fn frame(app: &App, width: u16, height: u16) -> String {
    let mut terminal = Terminal::new(TestBackend::new(width, height)).expect("test terminal");
    terminal.draw(|f| f.render_widget(app, f.area())).expect("draws");
    terminal.backend().to_string()
}

fn press(app: &mut App, code: KeyCode) {
    app.update(UiEvent::Key(KeyEvent::from(code)));
}

#[test]
fn frames_at_80x24_and_120x40() {
    for (w, h) in [(80, 24), (120, 40)] {
        let mut app = app();
        insta::assert_snapshot!(format!("running_{w}x{h}"), frame(&app, w, h));
        press(&mut app, KeyCode::Char(' '));
        insta::assert_snapshot!(format!("paused_{w}x{h}"), frame(&app, w, h));
        press(&mut app, KeyCode::Char('?'));
        insta::assert_snapshot!(format!("help_{w}x{h}"), frame(&app, w, h));
        press(&mut app, KeyCode::Esc);
        press(&mut app, KeyCode::Char('q'));
        insta::assert_snapshot!(format!("quit_{w}x{h}"), frame(&app, w, h));
    }
}

#[test]
fn any_size_draws_without_panic_and_small_ones_say_so() {
    let app = app();
    for w in 1..=130 {
        for h in [1, 2, 5, 15, 16, 24, 41] {
            let text = frame(&app, w, h);
            if w >= 60 && h >= 16 {
                assert!(text.contains("furrow"), "{w}x{h}");
            }
        }
    }
    insta::assert_snapshot!("too_small_40x10", frame(&app, 40, 10));
}
