//! Operating a run: pause, skip, replan and detach, at the runner (scripted, tick by tick)
//! and live (commands answering the run's own updates, so they land at fixed ticks), and a
//! left run resumed from its journal to exactly the run that was never left.

use std::collections::VecDeque;
use std::path::Path;
use std::sync::mpsc;
use std::sync::{Arc, Mutex};

use furrow::control::Limits;
use furrow::live::{
    AfterReplay, Candidate, Drive, LiveOptions, LiveRun, RunCommand, Snapshot, Update,
};
use furrow::mission::{self, Mission};
use furrow::planner::{Destination, Goal, Heading, PlannerKind, validate_to};
use furrow::program::{self, Outcome, Program, Replan};
use furrow::sim::journal::{Header, Journal};
use furrow::sim::{
    Detach, Directive, Event, PhaseReport, Report, SampleStatus, SimConfig, SimVehicle, Status,
    Supervisor, supervise,
};

use furrow::tui::{App, UiEvent};

use crate::support::{Recording, mission};
use furrow::robot::Robot;

/// Directives at fixed ticks; while paused, the next held one (or resume).
pub(crate) struct Script {
    pub(crate) at: VecDeque<(u64, Directive)>,
    pub(crate) held: VecDeque<Directive>,
    pub(crate) events: Vec<Event>,
    pub(crate) programs: Vec<(Replan, Program)>,
}

impl Script {
    pub(crate) fn new(at: &[(u64, Directive)], held: &[Directive]) -> Script {
        Script {
            at: at.iter().copied().collect(),
            held: held.iter().copied().collect(),
            events: Vec::new(),
            programs: Vec::new(),
        }
    }
}

impl Supervisor for Script {
    fn event(&mut self, event: &Event, _: &Status<'_>) {
        self.events.push(event.clone());
    }
    fn poll(&mut self, status: &Status<'_>) -> Option<Directive> {
        if self.at.front().is_some_and(|(tick, _)| *tick == status.tick) {
            return self.at.pop_front().map(|(_, d)| d);
        }
        None
    }
    fn wait(&mut self, _: &Status<'_>) -> Option<Directive> {
        Some(self.held.pop_front().unwrap_or(Directive::Resume))
    }
    fn replan(&mut self, mission: &Mission, what: &Replan) -> Program {
        let program = program::compile_with(mission, what, &|kind, field, robot, cost| {
            kind.build_for(field, robot, cost)
        });
        self.programs.push((what.clone(), program.clone()));
        program
    }
}

pub(crate) fn operated(
    m: &Mission,
    script: &mut Script,
) -> (Report, Vec<furrow::control::Command>) {
    let program = program::compile(m);
    let config = SimConfig::default();
    let mut vehicle = Recording::new(SimVehicle::at_start(m, config.noise, config.seed));
    let report = supervise(m, &program, &config, &mut vehicle, script);
    (report, vehicle.sent)
}

/// Every replanned trip passes the validator from where it starts.
fn validate_replans(m: &Mission, programs: &[(Replan, Program)]) {
    for (what, program) in programs {
        let mut at = what.start;
        for step in &program.steps {
            if let Outcome::Planned(trip) = &step.outcome {
                let goal = Destination::Sample(Goal { row: step.row, y_m: step.y_m });
                validate_to(&m.field, &Robot::AMIGA, at, goal, &trip.plan)
                    .unwrap_or_else(|v| panic!("replanned trip to sample {}: {v}", step.sample));
                at = trip.end;
            }
        }
    }
}

/// A tick 6 s into the demo mission's first lane drive of 10 m or more, before its first
/// sample (so tick n is command n: no dwell before it).
pub(crate) fn mid_lane(m: &Mission) -> u64 {
    first_phase_start(m, &|p| p.phase == "FollowLane" && p.planned_m >= 10.0) + 60
}

/// The tick `m`'s first phase that `is` says is starts at, before the first sample.
pub(crate) fn first_phase_start(m: &Mission, is: &dyn Fn(&PhaseReport) -> bool) -> u64 {
    let mut script = Script::new(&[], &[]);
    operated(m, &mut script);
    let mut started_s = 0.0;
    for e in &script.events {
        if let Event::PhaseDone { time_s, phase } = e {
            if is(phase) {
                return (started_s / 0.1_f64).round() as u64;
            }
            started_s = *time_s;
        }
    }
    panic!("no such phase before the first sample")
}

pub(crate) fn ok(report: &Report) -> usize {
    report.samples.iter().filter(|s| matches!(s.status, SampleStatus::Ok { .. })).count()
}

#[test]
fn a_pause_mid_lane_brakes_within_the_limits_and_the_run_still_samples_every_plant() {
    let m = mission("missions/demo.mission");
    let (plain, _) = operated(&m, &mut Script::new(&[], &[]));
    let tick = mid_lane(&m);
    let mut script = Script::new(&[(tick, Directive::Pause)], &[Directive::Speed { speed: 2.0 }]);
    let (report, sent) = operated(&m, &mut script);
    let at = tick as usize;
    assert_eq!(ok(&report), 4, "{report:#?}");
    assert!(report.detached.is_none());
    let limits = Limits::of(&m.robot);
    for pair in sent.windows(2) {
        assert!(limits.admits(pair[0], pair[1], 0.1), "{:?} -> {:?}", pair[0], pair[1]);
    }
    // Tick n is command n (no dwell before it): moving, then braking to rest.
    assert!(sent[at - 1].speed_mps.abs() > 0.2, "moving when paused: {:?}", sent[at - 1]);
    let rest = sent[at..].iter().position(|c| c.speed_mps == 0.0 && c.yaw_rate_rps == 0.0);
    let rest = at + rest.expect("the robot comes to rest");
    for pair in sent[at - 1..=rest].windows(2) {
        assert!(pair[1].speed_mps.abs() <= pair[0].speed_mps.abs(), "braking is monotone");
    }
    let operator: Vec<_> = script
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Operator { tick, held, directive, .. } => Some((*tick, *held, *directive)),
            _ => None,
        })
        .collect();
    let rest_tick = rest as u64 + 1;
    assert_eq!(
        operator,
        vec![
            (tick, false, Directive::Pause),
            (rest_tick, true, Directive::Speed { speed: 2.0 }),
            (rest_tick, true, Directive::Resume)
        ]
    );
    // The pause cost the braking and the start again, a few seconds at most.
    let extra = report.totals.sim_time_s - plain.totals.sim_time_s;
    assert!((0.0..10.0).contains(&extra), "the pause cost {extra} s");
}

#[test]
fn skipping_gives_up_the_sample_and_replans_the_rest_from_where_the_robot_stopped() {
    let m = mission("missions/demo.mission");
    let mut script = Script::new(&[(mid_lane(&m), Directive::Skip)], &[]);
    let (report, _) = operated(&m, &mut script);
    let first = &report.samples[0];
    assert_eq!(first.index, 1);
    assert_eq!(first.status, SampleStatus::Skipped { why: "skipped by the operator".into() });
    assert_eq!(ok(&report), 3, "{report:#?}");
    assert_eq!(script.programs.len(), 1);
    let (what, program) = &script.programs[0];
    assert_eq!(what.samples, vec![1, 2, 3]);
    assert_eq!(what.planner, None, "a skip keeps the mission's planners");
    // The robot stopped in lane 1 facing up (the fastest way to the first sample drives up
    // it to the alley), part way there.
    assert_eq!((what.start.lane, what.start.heading), (1, Heading::Up));
    assert!(what.start.y_m > 1.0 && what.start.y_m < 15.0, "{:?}", what.start);
    assert_eq!(program.totals.planned, 3);
    validate_replans(&m, &script.programs);
    assert!(
        script
            .events
            .iter()
            .any(|e| matches!(e, Event::Replanned { replan, .. } if replan.planned == 3))
    );
}

#[test]
fn replanning_takes_the_next_planner() {
    let m = mission("missions/demo.mission");
    let mut script = Script::new(&[(mid_lane(&m), Directive::Replan)], &[]);
    let (report, _) = operated(&m, &mut script);
    assert_eq!(ok(&report), 4, "{report:#?}");
    let (what, program) = &script.programs[0];
    // After astar come the DQN planners, which cannot plan on demo-8 (it has an alley), so
    // hybrid A*.
    assert_eq!(what.planner, Some(PlannerKind::HybridAstar));
    assert_eq!(what.samples, vec![0, 1, 2, 3], "the current sample is planned again");
    assert_eq!(program.planner, PlannerKind::HybridAstar);
    validate_replans(&m, &script.programs);
}

#[test]
fn a_planner_that_reaches_fewer_samples_is_refused() {
    // Sample 2's lanes are open only around the alley: the heuristic (row ends only) cannot
    // reach it, hybrid A* (the planner after the DQN ones, which cannot plan here) can.
    let dir = tempfile::tempdir().expect("tempdir");
    let field = dir.path().join("alley-only.yaml");
    std::fs::write(
        &field,
        "name: alley-only\nrows: 6\nrow_spacing_m: 0.76\nrow_length_m: 30.0\nalleys:\n  - { y_m: 15.0, width_m: 3.0 }\nblocked:\n  - { lane: 2, from_y_m: 0.0, to_y_m: 11.0 }\n  - { lane: 2, from_y_m: 19.0, to_y_m: 30.0 }\n  - { lane: 3, from_y_m: 0.0, to_y_m: 11.0 }\n  - { lane: 3, from_y_m: 19.0, to_y_m: 30.0 }\n",
    )
    .expect("field written");
    let text = format!(
        "mission \"m\" on field \"{}\"\nplanner hybrid-astar\nstart at lane 1, 0 m, heading up\nsample row 2 at 5 m\nsample row 3 at 13 m\n",
        field.display()
    );
    let c = mission::check(mission::Source::new(Path::new("m.mission"), text));
    let m = c.mission.unwrap_or_else(|| panic!("{:#?}", c.diagnostics));
    let mut script = Script::new(&[(20, Directive::Replan)], &[]);
    let (report, _) = operated(&m, &mut script);
    assert_eq!(ok(&report), 2, "{report:#?}");
    assert_eq!(script.programs.len(), 2, "heuristic tried, then hybrid-astar again");
    assert_eq!(script.programs[1].0.planner, None);
    let refused = script.events.iter().find_map(|e| match e {
        Event::Replanned { replan, .. } => Some(replan.clone()),
        _ => None,
    });
    let refused = refused.expect("a replan event");
    assert_eq!(refused.asked, PlannerKind::Heuristic);
    assert_eq!(refused.planner, PlannerKind::HybridAstar);
    let why = refused.refused.expect("refused");
    assert!(why.contains("heuristic plans only 1 of the 2"), "{why}");
    validate_replans(&m, &script.programs);
}

#[test]
fn detaching_ends_the_run_at_rest() {
    let m = mission("missions/demo.mission");
    let why = Detach::Hangup;
    let mut script = Script::new(&[(mid_lane(&m), Directive::Pause)], &[Directive::Detach { why }]);
    let (report, sent) = operated(&m, &mut script);
    assert_eq!(report.detached, Some(Detach::Hangup));
    assert!(report.samples.is_empty(), "left before the first sample");
    let last = sent.last().expect("commands");
    assert_eq!((last.speed_mps, last.yaw_rate_rps), (0.0, 0.0));
}

/// A live run of the demo mission as fast as possible, journaled at `journal`, with
/// `answer` turning the run's updates into commands (taken at the run's next tick).
pub(crate) fn live(
    journal: Journal,
    answer: impl FnMut(&Update) -> Vec<RunCommand> + Send + 'static,
) -> (Report, Vec<Update>) {
    live_at(10.0, journal, answer)
}

/// [`live`] with `fps` snapshots a second at most.
fn live_at(
    fps: f64,
    journal: Journal,
    answer: impl FnMut(&Update) -> Vec<RunCommand> + Send + 'static,
) -> (Report, Vec<Update>) {
    live_with(mission("missions/demo.mission"), fps, journal, answer)
}

/// A live run of `m` as fast as possible, with `fps` snapshots a second at most, journaled
/// at `journal`, `answer` turning the run's updates into commands.
pub(crate) fn live_with(
    m: Mission,
    fps: f64,
    journal: Journal,
    answer: impl FnMut(&Update) -> Vec<RunCommand> + Send + 'static,
) -> (Report, Vec<Update>) {
    let (tx, rx) = mpsc::channel();
    let updates = Arc::new(Mutex::new(Vec::new()));
    let seen = updates.clone();
    let commands = tx.clone();
    let mut answer = answer;
    let watch = move |update: Update| {
        for command in answer(&update) {
            let _ = commands.send(command);
        }
        seen.lock().expect("updates").push(update);
    };
    let options = LiveOptions { speed: 0.0, fps, after_replay: AfterReplay::Go };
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
    let updates = updates.lock().expect("updates").clone();
    (report, updates)
}

/// Operator commands answering the run: pause and resume after sample 1, skip on the way to
/// sample 3, and (when `leave`) pause and detach on the way to sample 4.
pub(crate) fn operator(leave: bool) -> impl FnMut(&Update) -> Vec<RunCommand> + Send + 'static {
    // Each pause is answered once, at the first snapshot that shows the run paused.
    let (mut pauses, mut answered) = (0, 0);
    move |update| match update {
        Update::Log(_, text) if text.starts_with("sample 1/4") => vec![RunCommand::Pause],
        Update::Log(_, text) if text.starts_with("sample 2/4") => vec![RunCommand::SkipSample],
        Update::Log(_, text) if text.starts_with("replanned") => vec![RunCommand::Pause],
        Update::Log(_, text) if text.starts_with("operator: pause") => {
            pauses += 1;
            Vec::new()
        }
        Update::Snapshot(s) if s.paused && answered < pauses => {
            answered += 1;
            match answered {
                // Speed 0: as fast as the machine can (recorded all the same).
                1 => vec![RunCommand::SetSpeed(0.0), RunCommand::Resume],
                _ if leave => vec![RunCommand::Detach(Detach::Hangup)],
                _ => vec![RunCommand::Resume],
            }
        }
        _ => Vec::new(),
    }
}

pub(crate) fn header() -> Header {
    let path = Path::new("missions/demo.mission");
    let text = std::fs::read_to_string(path).expect("mission text");
    // One start for every journal made here: their lines are compared.
    let started_utc = Some("2026-06-01T12:00:00Z".to_string());
    Header { started_utc, ..Header::new("demo", path, &text, 1) }
}

pub(crate) fn lines(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).expect("journal");
    text.lines().filter(|l| !l.contains("\"command\":\"detach\"")).map(String::from).collect()
}

#[test]
fn a_left_run_resumes_to_exactly_the_run_that_was_never_left() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (left_path, whole_path) = (dir.path().join("left.jsonl"), dir.path().join("whole.jsonl"));
    let journal = Journal::create(&left_path, &header()).expect("journal");
    let (left, updates) = live(journal, operator(true));
    assert_eq!(left.detached, Some(Detach::Hangup), "{left:#?}");
    let logged: Vec<&str> = updates
        .iter()
        .filter_map(|u| match u {
            Update::Log(_, text) => Some(text.as_str()),
            _ => None,
        })
        .collect();
    assert!(logged.iter().any(|t| t.starts_with("operator: skip")), "{logged:#?}");
    assert!(
        logged.iter().any(|t| t.starts_with("operator: speed: as fast as possible")),
        "{logged:#?}"
    );
    assert_eq!(left.samples.len(), 3, "samples 1 and 2 done, sample 3 skipped: {logged:#?}");

    let (journal, _) = Journal::resume(&left_path, &header()).expect("resumes");
    let (resumed, updates) = live(journal, |_| Vec::new());
    assert!(
        updates.iter().any(|u| matches!(u, Update::Log(_, t) if t.starts_with("resumed"))),
        "{updates:#?}"
    );
    let journal = Journal::create(&whole_path, &header()).expect("journal");
    let (whole, _) = live(journal, operator(false));
    assert_eq!(resumed, whole, "the resumed run is the run never left");
    assert_eq!(ok(&whole), 3);
    assert_eq!(lines(&left_path), lines(&whole_path), "the journals agree, line for line");
}

fn snapshots(updates: &[Update]) -> impl Iterator<Item = &Snapshot> {
    updates.iter().filter_map(|u| match u {
        Update::Snapshot(s) => Some(s.as_ref()),
        _ => None,
    })
}

fn logged(updates: &[Update]) -> Vec<&str> {
    updates
        .iter()
        .filter_map(|u| match u {
            Update::Log(_, text) => Some(text.as_str()),
            _ => None,
        })
        .collect()
}

#[test]
fn the_tuis_max_cross_track_error_is_the_max_of_what_was_shown() {
    // It was the largest of finished lane phases only: `0.006 m now, 0.000 m max`.
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = Journal::create(&dir.path().join("j.jsonl"), &header()).expect("journal");
    let (report, updates) = live_at(1000.0, journal, |_| Vec::new());
    let most = report.totals.max_cross_track_m;
    let (mut shown, mut nows) = (0.0_f64, 0);
    for s in snapshots(&updates) {
        if let Some(now) = s.cross_track_m {
            shown = shown.max(now);
            nows += 1;
        }
        assert!(s.cross_track_max_m >= shown, "{} max, {shown} shown", s.cross_track_max_m);
        assert!(s.cross_track_max_m <= most, "{} max, the report's {most}", s.cross_track_max_m);
    }
    assert!(nows > 0 && shown > 0.0, "{nows} snapshots in a lane");
    // The UI ends on the report's figure.
    let mut app = App::for_mission(&mission("missions/demo.mission"));
    for update in updates {
        app.update(UiEvent::Run(update));
    }
    assert_eq!(app.snapshot.cross_track_max_m, most);
}

#[test]
fn plan_statistics_count_per_planner_and_skipped_samples_apart() {
    // p (at once, as before the preview) after sample 1: hybrid-astar from then on; then n.
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = Journal::create(&dir.path().join("j.jsonl"), &header()).expect("journal");
    let (report, updates) = live(journal, |update| match update {
        Update::Log(_, t) if t.starts_with("sample 1/4") => vec![RunCommand::ReplanNextPlanner],
        Update::Log(_, t) if t.starts_with("replanned (the operator asked") => {
            vec![RunCommand::SkipSample]
        }
        _ => Vec::new(),
    });
    assert_eq!((report.totals.ok, report.totals.skipped), (3, 1), "{report:#?}");
    let all: Vec<&Snapshot> = snapshots(&updates).collect();
    let before = all.iter().rev().find(|s| s.replans == 0).expect("a snapshot before the replan");
    let astar_before = before.current_plans().expect("astar planned").clone();
    assert_eq!(astar_before.planner, "astar");
    let last = all.last().expect("snapshots");
    assert_eq!(last.planner, "hybrid-astar");
    let hybrid = last.current_plans().expect("hybrid-astar planned");
    let astar = last.plans.iter().find(|t| t.planner == "astar").expect("astar's calls");
    assert_eq!(astar, &astar_before, "astar's calls stay astar's");
    assert!(hybrid.calls >= 3, "{hybrid:?}");
    let (calls, ok) = (astar.calls + hybrid.calls, astar.ok + hybrid.ok);
    assert_eq!(
        last.plans.iter().map(|t| (t.calls, t.ok)).fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1)),
        (calls, ok)
    );
    // Sampled, skipped and failed apart, not "4 of 4 done".
    let counts = (last.samples_ok, last.samples_skipped, last.samples_failed);
    assert_eq!(counts, (3, 1, 0));
    assert_eq!(last.samples_finished(), 4);
}

/// `answer`, and a replan preview at every sample and at every stop (once per stop).
fn with_previews(
    mut answer: impl FnMut(&Update) -> Vec<RunCommand> + Send + 'static,
) -> impl FnMut(&Update) -> Vec<RunCommand> + Send + 'static {
    let mut asked_here = false;
    move |update| {
        let mut commands = Vec::new();
        match update {
            Update::Log(_, text) if text.starts_with("sample ") => {
                commands.push(RunCommand::PreviewReplan)
            }
            Update::Snapshot(s) if s.paused && !asked_here => {
                asked_here = true;
                commands.push(RunCommand::PreviewReplan);
            }
            Update::Snapshot(s) if !s.paused => asked_here = false,
            _ => {}
        }
        commands.extend(answer(update));
        commands
    }
}

#[test]
fn a_replan_preview_changes_nothing_in_the_run_its_journal_or_its_replay() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = |name: &str| dir.path().join(name);
    let journal = Journal::create(&path("plain.jsonl"), &header()).expect("journal");
    let (plain, _) = live(journal, operator(false));
    let journal = Journal::create(&path("previewed.jsonl"), &header()).expect("journal");
    let (previewed, updates) = live(journal, with_previews(operator(false)));
    assert_eq!(previewed, plain, "previews change nothing in the run");
    assert_eq!(lines(&path("previewed.jsonl")), lines(&path("plain.jsonl")));
    let candidates: Vec<&Candidate> =
        snapshots(&updates).filter_map(|s| s.candidate.as_deref()).collect();
    assert!(candidates.len() >= 4, "{}", candidates.len());
    let first = candidates[0];
    assert_eq!((first.current.as_str(), first.planner.as_str()), ("astar", "hybrid-astar"));
    assert_eq!((first.samples, first.current_planned, first.planned), (3, 3, 3));
    assert!(first.refused.is_none() && first.length_m > 0.0 && first.path.len() > 2);
    assert!(first.eta_s > first.time_s && first.current_eta_s > first.time_s);
    // On the way to the finish nothing is left to replan.
    let last = candidates.last().expect("candidates");
    assert_eq!(last.refused.as_deref(), Some("no sample is left to replan"), "{last:?}");
    // A left run with previews resumes to the run never left (and never previewed).
    let journal = Journal::create(&path("left.jsonl"), &header()).expect("journal");
    let (left, _) = live(journal, with_previews(operator(true)));
    assert!(left.detached.is_some());
    let (journal, _) = Journal::resume(&path("left.jsonl"), &header()).expect("resumes");
    let (resumed, _) = live(journal, |_| Vec::new());
    assert_eq!(resumed, plain);
    assert_eq!(lines(&path("left.jsonl")), lines(&path("plain.jsonl")));
}

#[test]
fn a_previewed_replan_is_applied_by_the_second_press_as_one_replan() {
    // The UI's two presses of p: a preview after sample 1, the replan when it is shown.
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = Journal::create(&dir.path().join("j.jsonl"), &header()).expect("journal");
    let (report, updates) = live(journal, |update| match update {
        Update::Log(_, t) if t.starts_with("sample 1/4") => vec![RunCommand::PreviewReplan],
        Update::Snapshot(s) if s.candidate.is_some() => vec![RunCommand::ReplanNextPlanner],
        _ => Vec::new(),
    });
    assert_eq!(ok(&report), 4, "{report:#?}");
    let text = std::fs::read_to_string(dir.path().join("j.jsonl")).expect("journal");
    assert_eq!(text.matches("\"command\":\"replan\"").count(), 1, "{text}");
    assert_eq!(text.matches("\"kind\":\"replan\"").count(), 1, "{text}");
    let candidate = snapshots(&updates).find_map(|s| s.candidate.clone()).expect("a candidate");
    let replanned = logged(&updates).into_iter().find(|t| t.starts_with("replanned"));
    let replanned = replanned.expect("a replan");
    let planned =
        format!("hybrid-astar plans {} of {} samples", candidate.planned, candidate.samples);
    assert!(replanned.contains(&planned), "{replanned} / {candidate:?}");
}

#[test]
fn replanning_an_order_fastest_mission_tours_the_samples_left_keeping_its_sequences() {
    let text = std::fs::read_to_string(format!("{}/missions/demo.mission", crate::support::ROOT))
        .expect("demo")
        .replace("planner astar", "planner astar\norder fastest")
        + "sequence \"plot-2\", \"plot-1\"\n";
    let c = mission::check(mission::Source::new(Path::new("missions/demo.mission"), text));
    let m = c.mission.unwrap_or_else(|| panic!("{:#?}", c.diagnostics));
    let mut script = Script::new(&[(mid_lane(&m), Directive::Replan)], &[]);
    let (report, _) = operated(&m, &mut script);
    assert_eq!(ok(&report), 4, "{report:#?}");
    let (what, program) = &script.programs[0];
    let tour = program.tour.expect("the replan is a tour of the samples left");
    assert!(tour.proven_optimal && tour.samples == what.samples.len());
    let order: Vec<usize> = program.steps.iter().map(|s| s.sample).collect();
    let at = |i: usize| order.iter().position(|&s| s == i);
    if let (Some(two), Some(one)) = (at(1), at(0)) {
        assert!(two < one, "plot-2 before plot-1: {order:?}");
    }
    let visited: Vec<usize> = report.samples.iter().map(|s| s.index - 1).collect();
    let pos = |i: usize| visited.iter().position(|&s| s == i).expect("visited");
    assert!(pos(1) < pos(0), "the run kept the sequence: {visited:?}");
    validate_replans(&m, &script.programs);
}
