//! Whole frames of the terminal UI, drawn with ratatui's TestBackend (snapshots).

use crossterm::event::{KeyCode, KeyEvent};
use furrow::control::Pose2;
use furrow::live::{Finished, Mark};
use furrow::program;
use furrow::sim::{self, SimConfig};
use furrow::tui::{App, Snapshot, UiEvent, Update};
use ratatui::Terminal;
use ratatui::backend::TestBackend;

use crate::support::mission;

/// The UI of the iowa-corn mission, part way to its first sample.
fn app() -> App {
    let m = mission("missions/iowa-corn.mission");
    let mut app = App::for_mission(&m);
    let mut marks = vec![Mark::Pending; m.samples.len()];
    marks[0] = Mark::Done;
    marks[1] = Mark::Current;
    marks[2] = Mark::Skipped;
    app.update(UiEvent::Run(Update::Snapshot(Box::new(Snapshot {
        time_s: 754.0,
        eta_s: Some(880.0),
        paused: false,
        planner: "astar".into(),
        pose: Some(Pose2 { x_m: 8.74, y_m: 45.2, yaw_rad: std::f64::consts::FRAC_PI_2 }),
        lane: 12,
        lanes: 48,
        row_length_m: 180.0,
        heading_up: true,
        phase: Some("follow lane 12 to 60.0 m, forward".into()),
        controller: Some("MPC"),
        target: Some("sample 2: row 12 at 60.0 m \"plot-102\"".into()),
        action: Some([0, 0]),
        next_phases: vec![
            "sample row 12 at 60.0 m".into(),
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
        marks,
        path: vec![(12.0, 45.2), (12.0, 60.0), (12.0, 60.0), (12.0, 0.0), (13.0, 0.0)],
    }))));
    for (t, line) in [
        (0.0, "planned 9 of 9 samples with astar: 669 m, est. 25 min 10 s"),
        (380.0, "sample 1/9 row 12 at 45.2 m: ok, stopped 0.004 m from it"),
        (402.0, "operator: skip the current sample"),
        (403.0, "replanned (the operator skipped a sample): astar plans 7 of 7 samples, 601 m"),
    ] {
        app.update(UiEvent::Run(Update::Log(t, line.into())));
    }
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
        press(&mut app, KeyCode::Esc);
        press(&mut app, KeyCode::Char('f'));
        insta::assert_snapshot!(format!("whole_field_{w}x{h}"), frame(&app, w, h));
    }
}

#[test]
fn a_finished_run_shows_its_recap() {
    let m = mission("missions/demo.mission");
    let report = sim::simulate(&m, &program::compile(&m), &SimConfig::default(), |_| {});
    for (w, h) in [(80, 24), (120, 40)] {
        let mut app = App::for_mission(&m);
        let finished = Finished { report: report.clone(), journal_error: None };
        app.update(UiEvent::Run(Update::Finished(Box::new(finished))));
        insta::assert_snapshot!(format!("done_{w}x{h}"), frame(&app, w, h));
        // The recap closes; the map shows every sample done.
        press(&mut app, KeyCode::Esc);
        assert!(frame(&app, w, h).contains("[DONE]"));
        press(&mut app, KeyCode::Char('q'));
        assert!(app.quit, "a finished run quits without asking");
    }
}

#[test]
fn any_size_draws_without_panic_and_small_ones_say_so() {
    let mut app = app();
    for overlay in [None, Some('?'), Some('q')] {
        if let Some(key) = overlay {
            press(&mut app, KeyCode::Char(key));
        }
        for w in 1..=130 {
            for h in [1, 2, 5, 15, 16, 24, 41] {
                let text = frame(&app, w, h);
                if w >= 60 && h >= 16 {
                    assert!(text.contains("furrow"), "{w}x{h}");
                }
            }
        }
        press(&mut app, KeyCode::Esc);
    }
    insta::assert_snapshot!("too_small_40x10", frame(&app, 40, 10));
}

#[test]
fn the_whole_field_shows_the_headland_obstacles() {
    // The yard's trailer and pole are outlined on the map; the same mission on the field
    // without them draws less.
    let m = mission("missions/yard-12.mission");
    let open = furrow::mission::Mission { field: m.field.without_obstacles(), ..m.clone() };
    let whole = |m: &furrow::mission::Mission| {
        let mut app = App::for_mission(m);
        press(&mut app, KeyCode::Char('f'));
        frame(&app, 120, 40)
    };
    let (with, without) = (whole(&m), whole(&open));
    let ink = |s: &str| s.chars().filter(|c| !c.is_whitespace()).count();
    assert!(ink(&with) > ink(&without), "{with}");
    insta::assert_snapshot!("yard_whole_field_120x40", with);
}
