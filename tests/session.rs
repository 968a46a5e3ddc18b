//! The run as one library type: a `Session` made from a request (the records asked for),
//! started on a command channel, driven by the test as the UI would, and resumed from its
//! journal; and a run that cannot be made leaves nothing behind.

use std::path::{Path, PathBuf};
use std::sync::mpsc;

use furrow::live::{AfterReplay, Drive, LiveOptions, RunCommand, Update};
use furrow::session::{Records, RunRequest, Session, SessionError};
use furrow::sim::{Detach, Report};

use crate::support::{ROOT, mission};

const DEMO: &str = "missions/demo.mission";

fn demo_file() -> PathBuf {
    Path::new(ROOT).join(DEMO)
}

/// A session of the demo mission with `records`, as `furrow sim` makes it; what it said.
fn session(records: Records) -> Result<(Session, Vec<String>), SessionError> {
    let file = demo_file();
    let text = std::fs::read_to_string(&file).expect("the demo mission");
    let m = mission(&file.display().to_string());
    let inputs = [file.as_path()];
    let request = RunRequest {
        mission_file: &file,
        mission_text: &text,
        seed: 4,
        records,
        inputs: &inputs,
        force: false,
        robot_file: None,
    };
    let prepared = Session::prepare(&request, &m)?;
    let mut said = Vec::new();
    let session = prepared.open(m, &mut |line: &str| said.push(line.to_string()))?;
    Ok((session, said))
}

/// Runs `session` to its end; `answer` may answer each update with commands.
fn drive(
    session: Session,
    mut answer: impl FnMut(&Update) -> Vec<RunCommand> + Send + 'static,
) -> Report {
    let (tx, rx) = mpsc::channel();
    let to_run = tx.clone();
    let options = LiveOptions { speed: 0.0, fps: 50.0, after_replay: AfterReplay::Go };
    let run = session.start((tx, rx), options, move |update| {
        for command in answer(&update) {
            let _ = to_run.send(command);
        }
    });
    run.join().expect("the run ends")
}

#[test]
fn a_session_makes_its_records_runs_and_resumes_from_its_journal() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = dir.path().join("demo.journal.jsonl");
    let mcap = dir.path().join("demo.mcap");
    let records =
        Records { journal: Some(journal.clone()), mcap: Some(mcap.clone()), ..Records::default() };
    let (s, said) = session(records).expect("a session");
    assert!(matches!(s.drive(), Drive::Simulator));
    assert_eq!(s.paths().journal, journal);
    assert_eq!(s.paths().sample_log, dir.path().join("demo.samples.csv"));
    assert_eq!(
        said,
        [
            format!("journal: {}", journal.display()),
            format!("sample log: {}", dir.path().join("demo.samples.csv").display()),
        ]
    );
    // Left at the first sample done, as a quit in the UI leaves it.
    let report = drive(s, |update| match update {
        Update::Log(_, text) if text.starts_with("sample 1/") => {
            vec![RunCommand::Pause, RunCommand::Detach(Detach::Quit)]
        }
        _ => Vec::new(),
    });
    assert_eq!(report.detached, Some(Detach::Quit), "{report:#?}");
    let done = report.samples.len();
    assert!(done >= 1 && done < mission(DEMO).samples.len(), "{done} samples");
    for file in [&journal, &mcap, &dir.path().join("demo.telemetry.jsonl")] {
        assert!(file.metadata().is_ok_and(|m| m.len() > 0), "{} written", file.display());
    }
    // Resumed: the journal replayed, the rest driven, every sample reached.
    let records = Records { resume: Some(journal.clone()), ..Records::default() };
    let (s, said) = session(records).expect("a resumed session");
    assert_eq!(said.first(), Some(&format!("resuming {}", journal.display())));
    let report = drive(s, |_| Vec::new());
    assert_eq!(report.detached, None);
    assert_eq!(report.samples.len(), mission(DEMO).samples.len(), "{report:#?}");
    assert!(
        report.samples.iter().all(|s| matches!(s.status, furrow::sim::SampleStatus::Ok { .. }))
    );
}

#[test]
fn a_session_that_cannot_be_made_makes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A journal that exists is resumed, never written over.
    let journal = dir.path().join("taken.journal.jsonl");
    std::fs::write(&journal, "not mine\n").expect("written");
    let refused = session(Records { journal: Some(journal.clone()), ..Records::default() });
    assert!(matches!(refused, Err(SessionError::Journal(_))), "{:?}", refused.err());
    assert_eq!(std::fs::read_to_string(&journal).expect("kept"), "not mine\n");
    // An output onto the mission itself is refused before anything is made.
    let onto_mission = Records {
        journal: Some(dir.path().join("new.journal.jsonl")),
        samples: Some(demo_file()),
        ..Records::default()
    };
    let refused = session(onto_mission);
    assert!(matches!(refused, Err(SessionError::Output(_))), "{:?}", refused.err());
    let mut left: Vec<_> =
        std::fs::read_dir(dir.path()).expect("dir").map(|e| e.expect("e").file_name()).collect();
    left.sort();
    assert_eq!(left, ["taken.journal.jsonl"]);
}
