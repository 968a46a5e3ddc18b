//! A paused run stays paused whatever the operator does next: a skip, a replan, a change of
//! speed or a fault that clears are carried out (and journaled) at rest, and only a resume
//! drives on. At the runner (scripted) and through the UI's own keys on a live run.

use std::sync::mpsc;
use std::sync::{Arc, Mutex};

use crossterm::event::{KeyCode, KeyEvent};
use furrow::control::Command;
use furrow::live::{AfterReplay, Drive, LiveOptions, LiveRun, RunCommand, Update};
use furrow::mission::Mission;
use furrow::program;
use furrow::robot::FieldPose;
use furrow::sim::journal::Journal;
use furrow::sim::{
    Directive, Event, LinkState, SimConfig, SimVehicle, Status, Supervisor, Vehicle, supervise,
};
use furrow::tui::{App, RunState, UiEvent};

use crate::operate::{Script, first_phase_start, header, mid_lane, ok, operated};
use crate::support::mission;

/// The operator's directives as the runner reports them: (tick, held, directive).
fn operator_events(events: &[Event]) -> Vec<(u64, bool, Directive)> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Operator { tick, held, directive, .. } => Some((*tick, *held, *directive)),
            _ => None,
        })
        .collect()
}

/// Paused mid-lane, the operator gives `asked`, then changes the speed, then resumes: all
/// three at the tick the robot came to rest (no control period, no motion, between them),
/// with `asked` carried out before the resume.
fn stays_paused_after(asked: Directive) {
    let m = mission("missions/demo.mission");
    let tick = mid_lane(&m);
    let speed = Directive::Speed { speed: 2.0 };
    let mut script = Script::new(&[(tick, Directive::Pause)], &[asked, speed, Directive::Resume]);
    let (report, _) = operated(&m, &mut script);
    let ops = operator_events(&script.events);
    assert_eq!(ops.len(), 4, "{ops:?}");
    assert_eq!(ops[0], (tick, false, Directive::Pause));
    let rest = ops[1].0;
    assert!(rest > tick, "braked first");
    assert_eq!(
        ops[1..],
        [(rest, true, asked), (rest, true, speed), (rest, true, Directive::Resume)],
        "still paused after {asked:?}: nothing moved until the resume"
    );
    // The replan happened while paused: between the directive and the resume.
    let at = |wanted: &dyn Fn(&Event) -> bool| script.events.iter().position(wanted);
    let asked_at = at(&|e| matches!(e, Event::Operator { directive, .. } if *directive == asked));
    let replanned = at(&|e| matches!(e, Event::Replanned { .. }));
    let resumed = at(&|e| matches!(e, Event::Operator { directive: Directive::Resume, .. }));
    assert!(asked_at < replanned && replanned < resumed, "{:#?}", script.events);
    let expected_ok = if asked == Directive::Skip { 3 } else { 4 };
    assert_eq!(ok(&report), expected_ok, "{report:#?}");
}

#[test]
fn a_replan_applied_while_paused_leaves_the_run_paused() {
    stays_paused_after(Directive::Replan);
}

#[test]
fn a_skip_while_paused_leaves_the_run_paused() {
    stays_paused_after(Directive::Skip);
}

#[test]
fn a_skip_while_paused_in_a_row_switch_waits_for_the_resume_and_the_switch_end() {
    // Half a second into the demo's first row switch.
    let m = mission("missions/demo.mission");
    let tick = first_phase_start(&m, &|p| p.phase == "SwitchLane") + 5;
    let mut script =
        Script::new(&[(tick, Directive::Pause)], &[Directive::Skip, Directive::Resume]);
    let (report, _) = operated(&m, &mut script);
    let ops = operator_events(&script.events);
    assert_eq!(ops.len(), 3, "{ops:?}");
    let rest = ops[1].0;
    assert_eq!(ops[1..], [(rest, true, Directive::Skip), (rest, true, Directive::Resume)]);
    // After the resume the switch is finished, and only then the skip is carried out.
    let resumed = script
        .events
        .iter()
        .position(|e| matches!(e, Event::Operator { directive: Directive::Resume, .. }))
        .expect("resumed");
    let after: Vec<&Event> = script.events[resumed + 1..].iter().take(3).collect();
    assert!(
        matches!(after[0], Event::PhaseDone { phase, .. } if phase.phase == "SwitchLane"),
        "{after:#?}"
    );
    assert!(
        matches!(after[1], Event::SampleDone { sample, .. }
            if matches!(sample.status, furrow::sim::SampleStatus::Skipped { .. })),
        "{after:#?}"
    );
    assert!(matches!(after[2], Event::Replanned { .. }), "{after:#?}");
    assert_eq!(ok(&report), 3, "{report:#?}");
}

/// Pauses 30 control periods into the finish trip, then answers the pause with `held`.
struct PausesOnTheFinish {
    into_finish: u32,
    held: Vec<Directive>,
    events: Vec<Event>,
}

impl Supervisor for PausesOnTheFinish {
    fn event(&mut self, event: &Event, _: &Status<'_>) {
        self.events.push(event.clone());
    }
    fn poll(&mut self, status: &Status<'_>) -> Option<Directive> {
        if !status.on_finish {
            return None;
        }
        self.into_finish += 1;
        (self.into_finish == 30).then_some(Directive::Pause)
    }
    fn wait(&mut self, _: &Status<'_>) -> Option<Directive> {
        Some(if self.held.is_empty() { Directive::Resume } else { self.held.remove(0) })
    }
}

#[test]
fn a_skip_on_the_way_to_the_finish_is_no_resume() {
    // Paused on the finish trip (the demo goes back to its start; nothing is left to skip):
    // a skip or a replan leaves it paused, and nothing is replanned.
    let m = mission("missions/demo.mission");
    let program = program::compile(&m);
    let config = SimConfig::default();
    let mut vehicle = SimVehicle::at_start(&m, config.noise, config.seed);
    let held = vec![Directive::Skip, Directive::Replan, Directive::Resume];
    let mut sup = PausesOnTheFinish { into_finish: 0, held, events: Vec::new() };
    let report = supervise(&m, &program, &config, &mut vehicle, &mut sup);
    assert_eq!(ok(&report), 4, "{report:#?}");
    let ops = operator_events(&sup.events);
    assert_eq!(ops.len(), 4, "{ops:?}");
    let rest = ops[1].0;
    assert!(ops[1..].iter().all(|(tick, held, _)| *tick == rest && *held), "{ops:?}");
    assert!(!sup.events.iter().any(|e| matches!(e, Event::Replanned { .. })));
}

/// A simulated robot with a link whose fault and estimate age the test sets: a real robot
/// as the runner sees it.
struct Faulty {
    inner: SimVehicle,
    fault: Arc<Mutex<Option<String>>>,
    age_s: Arc<Mutex<f64>>,
    sent: Vec<Command>,
}

impl Vehicle for Faulty {
    fn estimate(&mut self) -> FieldPose {
        self.inner.estimate()
    }
    fn true_pose(&self) -> FieldPose {
        self.inner.true_pose()
    }
    fn send(&mut self, command: Command) {
        self.sent.push(command);
        self.inner.send(command);
    }
    fn advance(&mut self, dt_s: f64) {
        self.inner.advance(dt_s);
    }
    fn time_s(&self) -> f64 {
        self.inner.time_s()
    }
    fn fault(&mut self) -> Option<String> {
        self.fault.lock().expect("fault").clone()
    }
    fn link(&self) -> Option<LinkState> {
        let age = *self.age_s.lock().expect("age");
        Some(LinkState {
            robot: "test robot".into(),
            connected: true,
            estimate_age_s: Some(age),
            converged: true,
            sigma_m: Some(0.02),
            ..LinkState::default()
        })
    }
}

/// Clears the fault while the run waits, answering "nothing yet" a few times (as a live
/// supervisor does while it shows the link), then resumes.
struct ClearsThenResumes {
    fault: Arc<Mutex<Option<String>>>,
    age_s: Arc<Mutex<f64>>,
    waits: u32,
    ages_seen: Vec<f64>,
    events: Vec<Event>,
}

impl Supervisor for ClearsThenResumes {
    fn event(&mut self, event: &Event, _: &Status<'_>) {
        self.events.push(event.clone());
    }
    fn poll(&mut self, _: &Status<'_>) -> Option<Directive> {
        None
    }
    fn wait(&mut self, status: &Status<'_>) -> Option<Directive> {
        self.waits += 1;
        self.ages_seen.extend(status.link.and_then(|l| l.estimate_age_s));
        // The fault clears at the second look; the link ages meanwhile.
        if self.waits == 2 {
            *self.fault.lock().expect("fault") = None;
        }
        *self.age_s.lock().expect("age") += 0.25;
        (self.waits >= 5).then_some(Directive::Resume)
    }
}

#[test]
fn a_fault_that_clears_while_paused_leaves_the_run_paused_and_the_link_is_shown_as_it_changes() {
    let m = mission("missions/demo.mission");
    let program = program::compile(&m);
    let config = SimConfig::default();
    let fault = Arc::new(Mutex::new(Some("the filter has not converged".to_string())));
    let age_s = Arc::new(Mutex::new(0.05));
    let mut vehicle = Faulty {
        inner: SimVehicle::at_start(&m, config.noise, config.seed),
        fault: fault.clone(),
        age_s: age_s.clone(),
        sent: Vec::new(),
    };
    let mut sup =
        ClearsThenResumes { fault, age_s, waits: 0, ages_seen: Vec::new(), events: vec![] };
    let report = supervise(&m, &program, &config, &mut vehicle, &mut sup);
    assert_eq!(ok(&report), 4, "{report:#?}");
    let faults = sup.events.iter().filter(|e| matches!(e, Event::Fault { .. })).count();
    assert_eq!(faults, 1);
    // It waited five times (the fault cleared at the second), and each look saw the link
    // as it was then.
    assert_eq!(sup.waits, 5);
    assert_eq!(sup.ages_seen.len(), 5);
    assert!(sup.ages_seen.windows(2).all(|w| w[1] > w[0]), "{:?}", sup.ages_seen);
    // The fault at the first tick: a zero twist at once, then the wait; the cleared fault
    // did not resume the run, the operator did (one tick later: the zero twist's period).
    let ops = operator_events(&sup.events);
    let fault_tick = sup.events.iter().find_map(|e| match e {
        Event::Fault { tick, .. } => Some(*tick),
        _ => None,
    });
    let fault_tick = fault_tick.expect("a fault");
    assert_eq!(ops, vec![(fault_tick + 1, true, Directive::Resume)]);
    let before_resume = &vehicle.sent[..=fault_tick as usize];
    assert!(before_resume.iter().all(|c| *c == Command::default()), "{before_resume:?}");
}

fn key(c: char) -> UiEvent {
    UiEvent::Key(KeyEvent::from(KeyCode::Char(c)))
}

#[test]
fn the_uis_space_p_p_leaves_the_run_paused_until_space() {
    // The UI's own keys on a live run: space (paused), p (the preview), p (apply), and only
    // the second space drives on.
    let m: Mission = mission("missions/demo.mission");
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = Journal::create(&dir.path().join("j.jsonl"), &header()).expect("journal");
    let (tx, rx) = mpsc::channel();
    let commands = tx.clone();
    let app = Arc::new(Mutex::new(App::for_mission(&m)));
    let seen = Arc::new(Mutex::new(Vec::new()));
    let (ui, log) = (app.clone(), seen.clone());
    let shown = Arc::new(Mutex::new(Vec::new()));
    let shown_paused = shown.clone();
    let mut step = 0;
    let watch = move |update: Update| {
        let mut app = ui.lock().expect("app");
        let text = match &update {
            Update::Log(_, t) | Update::Progress(_, t) => Some(t.clone()),
            _ => None,
        };
        let paused = matches!(&update, Update::Snapshot(s) if s.paused);
        let snapshot = matches!(&update, Update::Snapshot(_));
        let candidate = matches!(&update, Update::Snapshot(s) if s.candidate.is_some());
        app.update(UiEvent::Run(update));
        let mut keys = Vec::new();
        let replanned = text.as_deref().is_some_and(|t| t.starts_with("replanned"));
        let before = step;
        match step {
            0 if text.as_deref().is_some_and(|t| t.starts_with("sample 1/4")) => keys.push(' '),
            1 if paused => keys.push('p'),
            2 if candidate => keys.push('p'),
            // The snapshot after the replan: still paused; then space.
            3 if replanned => step += 1,
            4 if snapshot => {
                shown_paused.lock().expect("shown").push(paused);
                keys.push(' ');
            }
            _ => {}
        }
        if !keys.is_empty() {
            step += 1;
        }
        if let Some(t) = text {
            log.lock().expect("log").push((before, t, app.state));
        }
        for k in keys {
            for command in app.update(key(k)) {
                let _ = commands.send(command);
            }
        }
    };
    let options = LiveOptions { speed: 0.0, fps: 50.0, after_replay: AfterReplay::Go };
    let run = LiveRun::start(
        (tx, rx),
        m,
        SimConfig::default(),
        journal,
        options,
        Drive::Simulator,
        watch,
    );
    let report = run.join().expect("the run ends");
    assert_eq!(ok(&report), 4, "{report:#?}");
    let log = seen.lock().expect("log").clone();
    // From the replan to the resume: paused, and nothing driven.
    let replanned = log.iter().position(|(_, t, _)| t.starts_with("replanned")).expect("replan");
    let resumed =
        log.iter().position(|(_, t, _)| t.starts_with("operator: resume")).expect("resumed");
    assert!(replanned < resumed, "{log:#?}");
    assert_eq!(*shown.lock().expect("shown"), vec![true], "the snapshot after the replan");
    for (_, text, state) in &log[replanned..resumed] {
        assert_eq!(*state, RunState::Paused, "{text}: {log:#?}");
        assert!(!text.contains(" m in "), "driven while paused: {text}");
    }
}

#[test]
fn a_quit_during_a_samples_dwell_leaves_at_once_the_sample_not_taken() {
    // A ten-minute dwell at 20x: thirty seconds of wall clock the quit must not wait for.
    let text = std::fs::read_to_string("missions/demo.mission")
        .expect("demo")
        .replace("planner astar", "planner astar\nrobot dwell 600 s");
    let path = std::path::Path::new(crate::support::ROOT).join("missions/demo.mission");
    let checked = furrow::mission::check(furrow::mission::Source::new(&path, text));
    let m = checked.mission.unwrap_or_else(|| panic!("{:#?}", checked.diagnostics));
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = Journal::create(&dir.path().join("j.jsonl"), &header()).expect("journal");
    let (tx, rx) = mpsc::channel();
    let commands = tx.clone();
    let dwell_began = Arc::new(Mutex::new(None));
    let began = dwell_began.clone();
    let watch = move |update: Update| {
        if let Update::Snapshot(s) = &update
            && matches!(s.phase, Some(furrow::program::Phase::Sample { .. }))
        {
            let mut began = began.lock().expect("began");
            if began.is_none() {
                *began = Some(s.time_s);
                // The headless `quit`: brake, then leave.
                let _ = commands.send(RunCommand::Pause);
                let _ = commands.send(RunCommand::Detach(furrow::sim::Detach::Quit));
            }
        }
    };
    let options = LiveOptions { speed: 20.0, fps: 10.0, after_replay: AfterReplay::Go };
    let run = LiveRun::start(
        (tx, rx),
        m,
        SimConfig::default(),
        journal,
        options,
        Drive::Simulator,
        watch,
    );
    let report = run.join().expect("the run ends");
    assert_eq!(report.detached, Some(furrow::sim::Detach::Quit));
    let began = dwell_began.lock().expect("began").expect("a dwell began");
    // Left within the dwell: the run's clock never reached its end.
    assert!(report.totals.sim_time_s < began + 600.0, "{} s", report.totals.sim_time_s);
    let first = report.samples.first().expect("the sample left");
    let furrow::sim::SampleStatus::Failed { why } = &first.status else { panic!("{first:?}") };
    assert!(why.starts_with("not taken"), "{why}");
}

#[test]
fn after_a_replan_the_recaps_planned_distance_is_the_plan_driven() {
    // The recap counted the abandoned plan too (`planned 864 m, driven 752 m (-111.7 m)`).
    let m = mission("missions/demo.mission");
    let (plain, _) = operated(&m, &mut Script::new(&[], &[]));
    let mut script = Script::new(&[(mid_lane(&m), Directive::Replan)], &[]);
    let (report, _) = operated(&m, &mut script);
    let t = &report.totals;
    assert_eq!((t.replans, plain.totals.replans), (1, 0));
    assert!(t.abandoned_m > 1.0 && plain.totals.abandoned_m == 0.0, "{t:?}");
    // The plan driven: every phase's planned length, the one the replan cut short as far
    // as it was driven.
    let mut expected_m = 0.0;
    let mut last_phase = None;
    for event in &script.events {
        match event {
            Event::PhaseDone { phase, .. } => {
                expected_m += phase.planned_m;
                last_phase = Some(phase.clone());
            }
            Event::Replanned { .. } => {
                let cut = last_phase.take().expect("a phase before the replan");
                expected_m += cut.planned_m.min(cut.driven_m) - cut.planned_m;
            }
            _ => {}
        }
    }
    assert!((t.planned_m - expected_m).abs() < 1e-6, "{} against {expected_m}", t.planned_m);
    let recap = furrow::sim::render_recap(&report, None);
    assert!(recap.contains("; 1 replan gave up "), "{recap}");
}
