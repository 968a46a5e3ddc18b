//! What a journal keeps of each phase for `furrow calibrate`: its estimate (`planned_s`), its
//! pieces, and whether it was interrupted; and that journals of the furrow before them,
//! without any of these, still resume.

use std::path::Path;

use furrow::sim::Directive;
use furrow::sim::journal::Journal;

use crate::operate::{Script, header, lines, live, mid_lane, operated, operator};
use crate::support::mission;

/// A pause mid-lane interrupts the lane it falls in and nothing else: that phase's time
/// holds the braking, the wait and the start again. Without the pause no phase is.
#[test]
fn a_phase_with_a_directive_in_it_is_journaled_interrupted() {
    let m = mission("missions/demo.mission");
    let (plain, _) = operated(&m, &mut Script::new(&[], &[]));
    assert!(plain.phases.iter().all(|p| !p.interrupted));
    let mut script = Script::new(&[(mid_lane(&m), Directive::Pause)], &[]);
    let (paused, _) = operated(&m, &mut script);
    let interrupted: Vec<usize> =
        (0..paused.phases.len()).filter(|&i| paused.phases[i].interrupted).collect();
    assert_eq!(interrupted.len(), 1, "{:#?}", paused.phases);
    let phase = &paused.phases[interrupted[0]];
    assert_eq!(phase.phase, "FollowLane");
    assert!(phase.time_s > phase.planned_s + 1.0, "{phase:#?}");
    let line = furrow::sim::journal::line(&furrow::sim::Event::PhaseDone {
        time_s: 0.0,
        phase: phase.clone(),
    });
    assert!(line.contains("\"interrupted\":true"), "{line}");
}

/// `line` as the furrow before `furrow calibrate` wrote it: a phase line without what
/// follows `end_heading_deg` (`planned_s`, `pieces`, `interrupted`), the keys in its order.
fn as_older_furrow(line: &str) -> String {
    match line.find(",\"planned_s\":") {
        Some(at) if line.starts_with("{\"kind\":\"phase\"") => format!("{}}}", &line[..at]),
        _ => line.to_string(),
    }
}

fn rewrite(path: &Path, f: impl Fn(&str) -> String) {
    let text = std::fs::read_to_string(path).expect("journal");
    let lines: Vec<String> = text.lines().map(f).collect();
    std::fs::write(path, lines.join("\n") + "\n").expect("written");
}

/// A journal an older furrow left (a run paused, a sample skipped, then left) resumes: the
/// replay matches its phase lines without the keys they lack, and the run goes on to what
/// the run never left gives.
#[test]
fn a_journal_of_the_furrow_before_pieces_still_resumes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (left_path, whole_path) = (dir.path().join("left.jsonl"), dir.path().join("whole.jsonl"));
    let journal = Journal::create(&left_path, &header()).expect("journal");
    let _ = live(journal, operator(true));
    rewrite(&left_path, as_older_furrow);
    let text = std::fs::read_to_string(&left_path).expect("journal");
    assert!(!text.contains("pieces") && text.contains("\"kind\":\"phase\""), "{text}");
    let (journal, _) = Journal::resume(&left_path, &header()).expect("an old journal resumes");
    let (resumed, _) = live(journal, |_| Vec::new());
    let journal = Journal::create(&whole_path, &header()).expect("journal");
    let (whole, _) = live(journal, operator(false));
    assert_eq!(resumed, whole, "the resumed run is the run never left");
    // The lines the older furrow wrote are kept as they were; the new ones are this furrow's.
    let (left, whole) = (lines(&left_path), lines(&whole_path));
    assert_eq!(left.len(), whole.len());
    let old = left.iter().filter(|l| l.starts_with("{\"kind\":\"phase\"")).count();
    let new = left.iter().filter(|l| l.contains("\"pieces\"")).count();
    assert!(old > new && new > 0, "{old} phase lines, {new} with pieces");
    for (l, w) in left.iter().zip(&whole) {
        assert!(*l == as_older_furrow(w) || l == w, "{l}\n{w}");
    }
}
