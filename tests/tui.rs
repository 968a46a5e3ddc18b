//! Whole frames of the terminal UI, drawn with ratatui's TestBackend (snapshots).

use crossterm::event::{KeyCode, KeyEvent};
use furrow::live::{Finished, Mark, PlanTally};
use furrow::planner::Heading;
use furrow::program::{self, Crossing, Direction, Phase};
use furrow::robot::FieldPose;
use furrow::sim::{self, SimConfig};
use furrow::tui::{App, Snapshot, Target, UiEvent, Update, view};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::buffer::{Buffer, Cell};
use ratatui::layout::Rect;

use crate::support::mission;

/// Following lane `lane` up from `from_y_m` to `to_y_m`, forward at 1 m/s.
fn follow(lane: u32, from_y_m: f64, to_y_m: f64) -> Phase {
    let length_m = to_y_m - from_y_m;
    Phase::FollowLane {
        lane,
        from_y_m,
        to_y_m,
        heading: Heading::Up,
        direction: Direction::Forward,
        length_m,
        duration_s: length_m,
    }
}

/// The UI of the iowa-corn mission on its way to its third sample: the first sampled, the
/// second skipped (the robot was in lane 13 below it), the rest replanned from there.
fn app() -> App {
    let m = mission("missions/iowa-corn.mission");
    let mut app = App::for_mission(&m);
    let mut marks = vec![Mark::Pending; m.samples.len()];
    marks[0] = Mark::Done;
    marks[1] = Mark::Skipped;
    marks[2] = Mark::Current;
    app.update(UiEvent::Run(Update::Snapshot(Box::new(Snapshot {
        time_s: 754.0,
        eta_s: Some(1640.0),
        paused: false,
        planner: "astar".into(),
        pose: Some(FieldPose { x_m: 9.5, y_m: 45.0, yaw_rad: std::f64::consts::FRAC_PI_2 }),
        lane: 13,
        lanes: 48,
        row_length_m: 180.0,
        heading_up: true,
        phase: Some(follow(13, 45.0, 60.0)),
        facing_phase_end: true,
        target: Some(Target::Sample { index: 3, row: 30, y_m: 120.0, label: None }),
        action: Some([0, 0]),
        next_phases: vec![
            Phase::SwitchLane {
                at: Crossing::Alley(60.0),
                y_m: 60.0,
                from_lane: 13,
                to_lane: 30,
                heading: Heading::Up,
                via: Vec::new(),
                length_m: 12.92,
                duration_s: 21.0,
            },
            follow(30, 60.0, 120.0),
            Phase::Sample {
                row: 30,
                y_m: 120.0,
                label: None,
                dwell_s: 30.0,
                length_m: 0.0,
                duration_s: 30.0,
            },
        ],
        samples_ok: 1,
        samples_skipped: 1,
        samples_failed: 0,
        samples_total: 9,
        plans: vec![
            PlanTally {
                planner: "astar".into(),
                calls: 3,
                ok: 3,
                last_us: 0.8,
                mean_us: 0.7,
                max_us: 0.9,
            },
            PlanTally {
                planner: "heuristic".into(),
                calls: 2,
                ok: 2,
                last_us: 0.3,
                mean_us: 0.3,
                max_us: 0.4,
            },
        ],
        replans: 1,
        planned_m: 669.0,
        driven_m: 136.2,
        remaining_m: 608.0,
        budget: None,
        cross_track_m: Some(0.004),
        cross_track_max_m: 0.012,
        min_clearance_m: Some(0.19),
        marks,
        path: vec![(13.0, 45.0), (13.0, 60.0), (30.0, 60.0), (30.0, 120.0)],
        trail: vec![(4.0, 0.0), (12.0, 0.0), (12.0, 45.2), (12.0, 0.0), (13.0, 0.0), (13.0, 45.0)],
        candidate: None,
        fault: None,
        link: None,
    }))));
    for (t, line) in [
        (0.0, "planned 9 of 9 samples with astar: 669 m, est. 25 min 10 s"),
        (380.0, "sample 1/9 row 12 at 45.2 m: ok, stopped 0.004 m from it"),
        (402.0, "operator: skip the current sample"),
        (403.0, "sample 2/9 row 13 at 52 m: skipped: skipped by the operator"),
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

/// A real robot: marked in the header at every width, asked about before its first motion
/// (only `g` starts it), its link and localisation in a panel, a fault in the header and
/// the panel; speed keys do nothing.
#[test]
fn a_real_robot_is_marked_asked_about_and_its_link_shown() {
    use furrow::sim::{GpsState, LinkState};
    let link = LinkState {
        robot: "amiga-north".into(),
        connected: true,
        command_rate_hz: 20.0,
        latency_ms: Some(1.4),
        estimate_age_s: Some(0.04),
        converged: true,
        sigma_m: Some(0.021),
        reconnects: 1,
        gps: Some(GpsState {
            fixes: 412,
            baseline_m: 38.2,
            residual_m: Some(0.011),
            turned_deg: -1.42,
        }),
    };
    for (w, h) in [(80, 24), (120, 40)] {
        let mut ready =
            App::for_mission(&mission("missions/iowa-corn.mission")).on_robot("amiga-north");
        ready.snapshot.link = Some(link.clone());
        insta::assert_snapshot!(format!("robot_ready_{w}x{h}"), frame(&ready, w, h));
        for key in [' ', 'n', '+'] {
            press(&mut ready, KeyCode::Char(key));
        }
        assert!(!ready.go && ready.state == furrow::tui::RunState::Ready, "{:?}", ready.state);
        press(&mut ready, KeyCode::Char('g'));
        assert!(ready.go && ready.state == furrow::tui::RunState::Running);
        let mut app = app().on_robot("amiga-north");
        app.state = furrow::tui::RunState::Running;
        app.overlay = furrow::tui::Overlay::None;
        let mut snapshot = app.snapshot.clone();
        snapshot.link = Some(link.clone());
        app.update(UiEvent::Run(Update::Snapshot(Box::new(snapshot.clone()))));
        insta::assert_snapshot!(format!("robot_running_{w}x{h}"), frame(&app, w, h));
        press(&mut app, KeyCode::Char('+'));
        assert_eq!(app.speed, 1.0);
        snapshot.paused = true;
        snapshot.fault = Some("the filter's estimate is 0.42 s old (more than 0.30 s)".into());
        snapshot.link =
            Some(LinkState { connected: false, estimate_age_s: Some(0.42), ..link.clone() });
        app.update(UiEvent::Run(Update::Snapshot(Box::new(snapshot))));
        let text = frame(&app, w, h);
        insta::assert_snapshot!(format!("robot_fault_{w}x{h}"), text);
        assert!(
            text.contains("REAL ROBOT") && text.contains("[FAULT]") && text.contains("LINK DOWN")
        );
    }
    for w in 60..=130 {
        let app = app().on_robot("amiga-north");
        assert!(frame(&app, w, 24).lines().next().is_some_and(|l| l.contains("REAL ROBOT")));
    }
}

/// The fault panel's instruction was cut at 100 columns (`...within 200 ms); space`): the
/// fault and what clears it are shown whole at every size the UI draws in full.
#[test]
fn the_fault_panel_shows_the_fault_and_what_clears_it_whole_at_every_size() {
    let fault = "the link to the canbus service is down (no answer to a twist within 200 ms)";
    let mut app = app().on_robot("amiga-north");
    app.state = furrow::tui::RunState::Running;
    app.overlay = furrow::tui::Overlay::None;
    let mut snapshot = app.snapshot.clone();
    snapshot.paused = true;
    snapshot.fault = Some(fault.into());
    snapshot.link = Some(furrow::sim::LinkState {
        robot: "amiga-north".into(),
        estimate_age_s: Some(0.41),
        ..Default::default()
    });
    app.update(UiEvent::Run(Update::Snapshot(Box::new(snapshot))));
    for (w, h) in [(80, 24), (90, 24), (100, 24), (100, 30), (120, 40), (160, 50)] {
        let text = frame(&app, w, h);
        // The panel's lines, joined across their wrapping.
        let words: String = text
            .lines()
            .filter_map(|l| l.split("││").nth(1).or_else(|| l.split('│').nth(2)))
            .map(|l| l.trim_end_matches(['│', '"']).trim())
            .collect::<Vec<_>>()
            .join(" ");
        for part in [fault, "space resumes once it is cleared"] {
            let part_words: Vec<&str> = part.split_whitespace().collect();
            assert!(
                words
                    .split_whitespace()
                    .collect::<Vec<_>>()
                    .windows(part_words.len())
                    .any(|w| w == part_words),
                "{w}x{h}: `{part}` not whole in\n{text}"
            );
        }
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
                    // The header is never cut short of its help hint.
                    assert!(text.contains("? help"), "{w}x{h}: {text}");
                }
            }
        }
        press(&mut app, KeyCode::Esc);
    }
    insta::assert_snapshot!("too_small_40x10", frame(&app, 40, 10));
}

#[test]
fn the_whole_field_shows_the_headland_obstacles() {
    // The yard's trailer and pole (left of row 1, beyond the lanes) are drawn on the map as
    // `%`; the same mission on the field without them has none.
    let m = mission("missions/yard-12.mission");
    let open = furrow::mission::Mission { field: m.field.without_obstacles(), ..m.clone() };
    let whole = |m: &furrow::mission::Mission| {
        let mut app = App::for_mission(m);
        press(&mut app, KeyCode::Char('f'));
        frame(&app, 120, 40)
    };
    let (with, without) = (whole(&m), whole(&open));
    // The map is the frame's left 54 columns at 120x40.
    let obstacle =
        |s: &str| s.lines().flat_map(|l| l.chars().take(54)).filter(|c| *c == '%').count();
    assert!(obstacle(&with) > 0 && obstacle(&without) == 0, "{with}");
    insta::assert_snapshot!("yard_whole_field_120x40", with);
}

/// The map panel's inner lines of a frame: the map is the frame's left `width` columns.
fn map_lines(text: &str, width: usize) -> Vec<Vec<char>> {
    let lines: Vec<Vec<char>> = text
        .lines()
        .map(|l| l.trim_matches('"').chars().take(width).collect::<Vec<char>>())
        .collect();
    // Below the header and the map's top border, above its bottom border.
    let end = lines.iter().skip(2).position(|l| l.first() == Some(&'└')).map_or(2, |p| p + 2);
    lines[2..end].iter().map(|l| l[1..l.len() - 1].to_vec()).collect()
}

fn cols_of(line: &[char], c: char) -> Vec<usize> {
    line.iter().enumerate().filter(|(_, x)| **x == c).map(|(i, _)| i).collect()
}

#[test]
fn the_header_fits_80_columns_with_the_speed_and_the_help_hint() {
    let mut app = app();
    app.speed = 30.0;
    for w in 60..=130 {
        let text = frame(&app, w, 24);
        let header = text.lines().next().unwrap_or_default().trim_matches('"').trim_end();
        assert!(header.ends_with("30x  ? help"), "{w}: {header}");
        assert!(header.contains("[RUNNING] 00:12:34 ETA 00:27:20"), "{w}: {header}");
        assert!(header.contains("astar"), "{w}: {header}");
    }
    // At 80 columns the field goes first, and at 120 nothing.
    let at = |app: &App, w| frame(app, w, 24).lines().next().unwrap_or_default().to_string();
    assert!(at(&app, 80).contains("furrow  nitrate-v6 | astar [RUNNING]"), "{}", at(&app, 80));
    assert!(at(&app, 120).contains("nitrate-v6 | iowa-corn | astar"), "{}", at(&app, 120));
    // A long mission name is shortened, never the hint.
    app.mission = "nitrate-survey-of-the-north-block-2025".into();
    let header = at(&app, 70);
    assert!(
        header.contains(" nitrate-survey") && header.contains("~ | astar [RUNNING]"),
        "{header}"
    );
    assert!(header.trim_matches('"').trim_end().ends_with("? help"), "{header}");
}

#[test]
fn the_current_action_keeps_its_then_lines_at_80x24() {
    let text = frame(&app(), 80, 24);
    for then in [
        "then switch in the alley at 60 m to lane 30",
        "then follow lane 30 to 120.0 m, forward",
        "then sample row 30 at 120.0 m",
    ] {
        assert!(text.contains(then), "{then}: {text}");
    }
    assert!(text.contains("follow lane 13 to 60.0 m, forward [MPC], action [0, 0]"), "{text}");
}

#[test]
fn the_event_log_wraps_its_long_lines_and_e_shows_it_full_height() {
    let mut app = app();
    let text = frame(&app, 80, 24);
    // The replan line, too long for 78 columns, is wrapped, not cut.
    assert!(text.contains("astar plans 7 of 7"), "{text}");
    assert!(text.contains("         samples, 601 m"), "{text}");
    press(&mut app, KeyCode::Char('e'));
    let text = frame(&app, 80, 24);
    insta::assert_snapshot!("events_full_80x24", text);
    for (_, line) in &app.log {
        let start: String = line.chars().take(30).collect();
        assert!(text.contains(&start), "{start}: {text}");
    }
    assert!(!text.contains("plan statistics"), "the log takes the screen");
    press(&mut app, KeyCode::Char('e'));
    assert!(frame(&app, 80, 24).contains("plan statistics"));
}

#[test]
fn the_map_draws_evenly_spaced_rows_at_every_zoom() {
    for (w, h, map_width) in [(80, 24, 22), (100, 30, 45), (120, 40, 54)] {
        for zoom in [1.0, 2.0, 4.0, 8.0, 16.0, 64.0] {
            let mut app = app();
            app.zoom = zoom;
            let text = frame(&app, w, h);
            let lines = map_lines(&text, map_width);
            let rows = lines.iter().map(|l| cols_of(l, '│')).max_by_key(Vec::len);
            let rows = rows.unwrap_or_default();
            assert!(rows.len() >= 2, "{w}x{h} at {zoom}x: {text}");
            let gaps: Vec<usize> = rows.windows(2).map(|p| p[1] - p[0]).collect();
            assert!(gaps.iter().all(|g| *g == gaps[0] && *g >= 2), "{w}x{h} at {zoom}x: {text}");
            // No row runs along the panel's border.
            assert!(rows[0] > 0 && *rows.last().unwrap_or(&0) < map_width - 3, "{text}");
        }
    }
}

#[test]
fn the_map_draws_the_path_apart_from_the_rows_and_the_driven_part_apart_from_the_path() {
    // Lane 13 at 45 m, heading up: driven from 0 m (`.`), ahead to 60 m (`:`); the rows `│`.
    let text = frame(&app(), 80, 24);
    let lines = map_lines(&text, 22);
    let robot = lines.iter().position(|l| l.contains(&'^')).expect("the robot");
    let col = cols_of(&lines[robot], '^')[0];
    let column: Vec<char> = lines.iter().map(|l| l[col]).collect();
    let (above, below) = (&column[..robot], &column[robot + 1..]);
    assert!(above.contains(&':') && !above.contains(&'.'), "{column:?}: {text}");
    assert!(below.iter().all(|c| *c == '.'), "{column:?}: {text}");
    // Beside the robot's lane, the rows; the path is in no row's column.
    assert_eq!(lines[robot + 2][col - 1], '│', "{text}");
    assert_eq!(lines[robot + 2][col + 1], '│', "{text}");
}

#[test]
fn the_whole_field_of_48_rows_is_drawn_by_every_kth_row_with_its_scale() {
    let mut app = app();
    press(&mut app, KeyCode::Char('f'));
    let text = frame(&app, 80, 24);
    assert!(text.contains("every 5th row"), "{text}");
    let lines = map_lines(&text, 22);
    // Rows 5, 10, ..., 45: nine, spaced alike; not a solid block.
    let rows = cols_of(&lines[3], '│');
    assert_eq!(rows.len(), 9, "{text}");
    assert!(rows.windows(2).all(|p| p[1] - p[0] == 2), "{text}");
    let ink = lines.iter().flatten().filter(|c| !c.is_whitespace()).count();
    assert!(ink < lines.len() * 20 * 2 / 3, "{text}");
}

#[test]
fn a_replan_candidate_is_shown_against_the_plan_in_use_before_it_is_applied() {
    use furrow::live::{Candidate, RunCommand};
    let mut app = app();
    assert_eq!(
        app.update(UiEvent::Key(KeyEvent::from(KeyCode::Char('p')))),
        vec![RunCommand::PreviewReplan]
    );
    insta::assert_snapshot!("replan_asked_80x24", frame(&app, 80, 24));
    // astar -> hybrid-astar -> heuristic on the run: 1,272 m against 601 m.
    let candidate = Candidate {
        current: "astar".into(),
        planner: "heuristic".into(),
        time_s: 754.0,
        replans: 1,
        finished: 2,
        samples: 7,
        current_planned: 7,
        planned: 7,
        current_m: 601.0,
        current_eta_s: 1313.0,
        length_m: 1272.0,
        eta_s: 2598.0,
        refused: None,
        compute_ms: 1.2,
        path: vec![(13.0, 45.0), (13.0, 0.0), (20.0, 0.0), (20.0, 100.0)],
        fit: None,
    };
    let mut snapshot = app.snapshot.clone();
    snapshot.candidate = Some(Box::new(candidate));
    app.update(UiEvent::Run(Update::Snapshot(Box::new(snapshot))));
    let text = frame(&app, 80, 24);
    insta::assert_snapshot!("replan_much_longer_80x24", text);
    assert!(text.contains("+671 m (+112%), ETA +21 min 25 s"), "{text}");
    // Its path is on the map (+), apart from the plan's (:).
    assert!(map_lines(&text, 22).iter().flatten().any(|c| *c == '+'), "{text}");
    assert!(app.update(UiEvent::Key(KeyEvent::from(KeyCode::Char('p')))).is_empty());
    assert_eq!(
        app.update(UiEvent::Key(KeyEvent::from(KeyCode::Char('y')))),
        vec![RunCommand::ReplanNextPlanner]
    );
}

/// The UI in the states the layout tells apart, by name: running, paused with a fault on a
/// real robot, a replan candidate shown (and asked for), the help open, a real robot
/// running, the event log full height with a candidate.
fn layout_states() -> Vec<(&'static str, App)> {
    use furrow::live::Candidate;
    let mut paused = app();
    press(&mut paused, KeyCode::Char(' '));
    let mut help = app();
    press(&mut help, KeyCode::Char('?'));
    let mut asked = app();
    press(&mut asked, KeyCode::Char('p'));
    let mut candidate = asked.clone();
    let mut snapshot = candidate.snapshot.clone();
    snapshot.candidate = Some(Box::new(Candidate {
        current: "astar".into(),
        planner: "heuristic".into(),
        time_s: 754.0,
        replans: 1,
        finished: 2,
        samples: 7,
        current_planned: 7,
        planned: 7,
        current_m: 601.0,
        current_eta_s: 1313.0,
        length_m: 1272.0,
        eta_s: 2598.0,
        refused: None,
        compute_ms: 1.2,
        path: vec![(13.0, 45.0), (13.0, 0.0), (20.0, 0.0), (20.0, 100.0)],
        fit: None,
    }));
    candidate.update(UiEvent::Run(Update::Snapshot(Box::new(snapshot))));
    let mut log_full = candidate.clone();
    press(&mut log_full, KeyCode::Char('e'));
    let mut robot = app().on_robot("amiga-north");
    robot.state = furrow::tui::RunState::Running;
    robot.overlay = furrow::tui::Overlay::None;
    let mut snapshot = robot.snapshot.clone();
    snapshot.link = Some(furrow::sim::LinkState {
        robot: "amiga-north".into(),
        connected: true,
        estimate_age_s: Some(0.04),
        ..Default::default()
    });
    robot.update(UiEvent::Run(Update::Snapshot(Box::new(snapshot.clone()))));
    let mut fault = robot.clone();
    snapshot.paused = true;
    snapshot.fault =
        Some("the link to the canbus service is down (no answer to a twist within 200 ms)".into());
    fault.update(UiEvent::Run(Update::Snapshot(Box::new(snapshot))));
    let mut fault_replan = fault.clone();
    press(&mut fault_replan, KeyCode::Char('p'));
    vec![
        ("running", app()),
        ("paused", paused),
        ("help", help),
        ("replan asked", asked),
        ("replan candidate", candidate),
        ("events full height, replan candidate", log_full),
        ("real robot", robot),
        ("real robot paused with a fault", fault),
        ("real robot paused with a fault, replan asked", fault_replan),
    ]
}

/// `panel` of `app` drawn alone into a `width` x `height` buffer whose every cell was `¤`.
fn alone(app: &App, panel: view::Panel, area: Rect, width: u16, height: u16) -> Buffer {
    let mut terminal = Terminal::new(TestBackend::new(width, height)).expect("test terminal");
    terminal
        .draw(|f| {
            let buf = f.buffer_mut();
            for cell in &mut buf.content {
                cell.set_symbol("¤");
            }
            view::draw(app, panel, area, buf);
        })
        .expect("draws");
    terminal.backend().buffer().clone()
}

/// The replan box was drawn over the plan statistics and the current action, cutting their
/// words: every panel draws inside its own area only, and no two panels' areas overlap
/// (only a popup, the help or a question, is drawn over the others, within the screen).
#[test]
fn each_panel_draws_only_in_its_own_area_and_no_two_areas_overlap() {
    for (state, app) in layout_states() {
        for (w, h) in [(80, 24), (100, 30), (120, 40)] {
            let screen = Rect::new(0, 0, w, h);
            let panels = view::layout(&app, screen);
            let names: Vec<view::Panel> = panels.iter().map(|(p, _)| *p).collect();
            assert_eq!(
                names.contains(&view::Panel::ReplanBox),
                state.contains("replan"),
                "{state} at {w}x{h}: {names:?}"
            );
            let tiles: Vec<&(view::Panel, Rect)> =
                panels.iter().filter(|(p, _)| !p.is_popup()).collect();
            for (i, (panel, area)) in tiles.iter().enumerate() {
                for (other, other_area) in &tiles[i + 1..] {
                    assert!(
                        !area.intersects(*other_area),
                        "{state} at {w}x{h}: {panel:?} {area:?} overlaps {other:?} {other_area:?}"
                    );
                }
            }
            for (panel, area) in &panels {
                assert_eq!(screen.intersection(*area), *area, "{state}: {panel:?} {area:?}");
                let buf = alone(&app, *panel, *area, w, h);
                let untouched = Cell::default().set_symbol("¤").clone();
                let outside: Vec<(u16, u16)> = screen
                    .positions()
                    .filter(|&p| !area.contains(p) && buf[p] != untouched)
                    .map(|p| (p.x, p.y))
                    .collect();
                assert!(
                    outside.is_empty(),
                    "{state} at {w}x{h}: {panel:?} in {area:?} wrote at {outside:?}"
                );
            }
        }
    }
}

#[test]
fn a_run_past_its_budget_is_shown_over_and_the_replan_box_offers_what_keeps_it() {
    use furrow::live::{Candidate, Fit};
    use furrow::mission::Budget;
    use furrow::program::BudgetLeft;
    let mut app = app();
    let over = BudgetLeft { budget: Budget::DurationS(1500.0), used: 754.0, needed: 886.0 };
    let mut snapshot = app.snapshot.clone();
    snapshot.budget = Some(over);
    app.update(UiEvent::Run(Update::Snapshot(Box::new(snapshot.clone()))));
    let text = frame(&app, 120, 40);
    // The header's ETA against the budget, and the statistics say by how much.
    assert!(text.contains("ETA 00:27:20 OVER 00:25:00"), "{text}");
    assert!(text.contains("OVER budget 25 min 00 s: ETA 27 min 20 s, 2 min 20 s over"), "{text}");
    press(&mut app, KeyCode::Char('p'));
    let fit = Fit {
        left_out: vec![(7, Some("north".into())), (9, None)],
        planned: 5,
        length_m: 410.0,
        eta_s: 1460.0,
        budget: BudgetLeft { needed: 706.0, ..over },
    };
    snapshot.candidate = Some(Box::new(Candidate {
        current: "astar".into(),
        planner: "hybrid-astar".into(),
        time_s: 754.0,
        replans: 1,
        finished: 2,
        samples: 7,
        current_planned: 7,
        planned: 7,
        current_m: 601.0,
        current_eta_s: 1640.0,
        length_m: 590.0,
        eta_s: 1652.0,
        refused: None,
        compute_ms: 1.2,
        path: vec![(13.0, 45.0), (13.0, 0.0), (20.0, 0.0), (20.0, 100.0)],
        fit: Some(fit),
    }));
    app.update(UiEvent::Run(Update::Snapshot(Box::new(snapshot))));
    let text = frame(&app, 120, 40);
    insta::assert_snapshot!("replan_over_budget_120x40", text);
    assert!(text.contains("astar passes its budget"), "{text}");
    assert!(text.contains("b: leave out samples 7 (north), 9 and keep astar"), "{text}");
    assert_eq!(
        app.update(UiEvent::Key(KeyEvent::from(KeyCode::Char('b')))),
        vec![furrow::live::RunCommand::FitBudget]
    );
    // Without a plan that keeps the budget on show, b does nothing (and says why).
    assert!(app.update(UiEvent::Key(KeyEvent::from(KeyCode::Char('b')))).is_empty());
    let (_, last) = app.log.last().expect("a log line");
    assert!(last.starts_with("key b ignored: "), "{last}");
}
