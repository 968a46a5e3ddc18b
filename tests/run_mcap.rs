//! A run's MCAP file for Foxglove and the telemetry trace it is made from: written live
//! (`--mcap`), rebuilt afterwards (`furrow export`), read back with the `mcap` crate's own
//! reader; a killed run's file is readable up to its last complete chunk; and the Python
//! `mcap` package (an independent reader) reads every message.

use std::collections::BTreeMap;
use std::path::Path;

use furrow::records::mcap_file::TOPICS;

use crate::amiga_run::{finish, path, start, wait_for};
use crate::support::{furrow, stderr, stdout};

const MISSION: &str = "missions/iowa-corn-gps.mission";

/// The messages of an MCAP file by topic (their JSON), and whether the file ended in an
/// error (a cut file) after them.
fn messages(file: &Path) -> (BTreeMap<String, Vec<serde_json::Value>>, Option<String>) {
    let bytes = std::fs::read(file).expect("the MCAP file");
    let mut by_topic: BTreeMap<String, Vec<serde_json::Value>> = BTreeMap::new();
    let mut last_time = 0;
    for message in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let message = match message {
            Ok(m) => m,
            Err(e) => return (by_topic, Some(e.to_string())),
        };
        assert!(message.log_time >= last_time, "in time order");
        last_time = message.log_time;
        assert_eq!(message.channel.message_encoding, "json");
        let schema = message.channel.schema.as_ref().expect("a schema");
        let (_, expected, _) =
            TOPICS.iter().find(|(t, _, _)| *t == message.channel.topic).expect("a known topic");
        assert_eq!((schema.name.as_str(), schema.encoding.as_str()), (*expected, "jsonschema"));
        let value = serde_json::from_slice(&message.data).expect("a JSON message");
        by_topic.entry(message.channel.topic.clone()).or_default().push(value);
    }
    (by_topic, None)
}

#[test]
fn a_simulated_run_is_an_mcap_file_with_every_topic_and_export_rebuilds_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (journal, live) = (dir.path().join("m.journal.jsonl"), dir.path().join("live.mcap"));
    let out = furrow(&["sim", MISSION, "--journal", path(&journal), "--mcap", path(&live)], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(stdout(&out).contains(&format!("mcap: {}", live.display())));
    let (topics, cut) = messages(&live);
    assert_eq!(cut, None);
    let poses = &topics["/robot/pose"];
    assert_eq!(poses.len(), topics["/tf"].len());
    assert_eq!(poses.len(), topics["/control"].len());
    // The control rate: one pose a 0.1 s period (and one at each sample's dwell).
    let trace = std::fs::read_to_string(dir.path().join("m.telemetry.jsonl")).expect("trace");
    assert_eq!(poses.len(), trace.matches("{\"kind\":\"pose\"").count());
    // 8 min 56 s simulated: 0.1 s periods, less the three 30 s dwells (one tick each).
    assert!((4400..4500).contains(&poses.len()), "{}", poses.len());
    assert_eq!(topics["/robot/gps"].len(), poses.len() / 5, "two fixes a second");
    assert_eq!((topics["/field"].len(), topics["/plan"].len()), (1, 1));
    assert_eq!((topics["/map/field"].len(), topics["/map/plan"].len()), (1, 1));
    // The samples, in the order taken, each with its visit and label.
    let samples = &topics["/samples"];
    let labels: Vec<&str> = samples.iter().filter_map(|s| s["label"].as_str()).collect();
    assert_eq!(labels, ["gps-3", "gps-1", "gps-2"]);
    assert_eq!(samples[1]["visit"], 2);
    assert!(topics["/log"].iter().any(|l| {
        l["message"].as_str().is_some_and(|m| m.starts_with("sample 1/3 (mission #3, gps-3)"))
    }));
    // The pose is where the robot was: on the field, facing along the rows at the start.
    let first = &poses[0]["pose"];
    assert!((first["position"]["x"].as_f64().expect("x") - 2.66).abs() < 0.01, "{first}");
    let fix = &topics["/robot/gps"][0];
    assert!((fix["latitude"].as_f64().expect("lat") - 42.0203).abs() < 0.001, "{fix}");
    assert_eq!(fix["position_covariance"].as_array().map(Vec::len), Some(9));
    let rows = &topics["/field"][0]["entities"][0];
    assert_eq!(rows["id"], "rows");
    let geojson: serde_json::Value =
        serde_json::from_str(topics["/map/field"][0]["geojson"].as_str().expect("text"))
            .expect("GeoJSON");
    assert_eq!(geojson["type"], "FeatureCollection");
    // `furrow export` rebuilds the same file from the journal and the trace.
    let exported = dir.path().join("exported.mcap");
    let out = furrow(&["export", path(&journal), "--mcap", path(&exported)], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(std::fs::read(&exported).expect("read"), std::fs::read(&live).expect("read"));
    let again = furrow(&["export", path(&journal), "--mcap", path(&exported)], "");
    assert_eq!(again.status.code(), Some(4), "never over a file without --force");
}

/// A run killed mid-way leaves an MCAP file readable up to its last complete chunk (each
/// sample closes one), and `furrow export` makes a complete file of the run so far.
#[test]
fn a_killed_runs_mcap_reads_to_its_last_chunk_and_export_completes_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let live = killed_run(dir.path());
    let journal = dir.path().join("k.journal.jsonl");
    let (topics, cut) = messages(&live);
    assert!(cut.is_some(), "the file ends mid-chunk: no summary");
    assert_eq!(topics.get("/samples").map(Vec::len), Some(1), "the first sample's chunk is whole");
    let partial = topics["/robot/pose"].len();
    assert!(partial > 500, "{partial} poses");
    let exported = dir.path().join("e.mcap");
    let out = furrow(&["export", path(&journal), "--mcap", path(&exported)], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let (whole, cut) = messages(&exported);
    assert_eq!(cut, None, "complete");
    assert!(whole["/robot/pose"].len() >= partial);
    let bytes = std::fs::read(&exported).expect("read");
    let summary = mcap::Summary::read(&bytes).expect("read").expect("a summary");
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count as usize, whole.values().map(Vec::len).sum::<usize>());
}

/// A run paced at 40 times real time, killed (SIGKILL) just after its first sample: its
/// MCAP file, `DIR/k.mcap` (the journal `DIR/k.journal.jsonl`).
fn killed_run(dir: &Path) -> std::path::PathBuf {
    let (journal, live) = (dir.join("k.journal.jsonl"), dir.join("k.mcap"));
    let args =
        ["sim", MISSION, "--speed", "40", "--journal", path(&journal), "--mcap", path(&live)];
    let (mut child, lines) = start(&args);
    let mut seen = Vec::new();
    assert!(wait_for(&lines, "sample 1/3", 60.0, &mut seen), "{seen:#?}");
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.kill().expect("killed");
    let _ = finish(child, 10.0);
    live
}

#[test]
fn export_says_what_is_missing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = dir.path().join("j.jsonl");
    let out = furrow(&["sim", "missions/demo.mission", "--journal", path(&journal)], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    std::fs::remove_file(dir.path().join("j.telemetry.jsonl")).expect("removed");
    let out = furrow(&["export", path(&journal), "--mcap", path(&dir.path().join("x.mcap"))], "");
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("no telemetry beside the journal"), "{}", stderr(&out));
    let not_journal = dir.path().join("j.samples.csv");
    let out =
        furrow(&["export", path(&not_journal), "--mcap", path(&dir.path().join("y.mcap"))], "");
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("is not a furrow journal"), "{}", stderr(&out));
}

/// A journal beside another mission's trace (files copied or renamed): its poses would be
/// drawn on the journal's field, so `furrow export` refuses and says so.
#[test]
fn export_refuses_a_trace_of_another_mission() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (demo, yard) = (dir.path().join("demo.jsonl"), dir.path().join("yard.jsonl"));
    for (mission, journal) in
        [("missions/demo.mission", &demo), ("missions/yard-12.mission", &yard)]
    {
        let out = furrow(&["sim", mission, "--journal", path(journal)], "");
        assert_eq!(out.status.code(), Some(0), "{mission}: {}", stderr(&out));
    }
    let mcap = dir.path().join("x.mcap");
    let export = || furrow(&["export", path(&demo), "--mcap", path(&mcap)], "");
    std::fs::copy(dir.path().join("demo.telemetry.jsonl"), dir.path().join("own.jsonl"))
        .expect("kept");
    std::fs::copy(dir.path().join("yard.telemetry.jsonl"), dir.path().join("demo.telemetry.jsonl"))
        .expect("copied");
    let out = export();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let text = stderr(&out);
    assert!(text.contains("is of mission \"yard\", the journal of mission \"demo\""), "{text}");
    assert!(!mcap.exists(), "nothing written");
    // Its own trace back, it exports.
    std::fs::copy(dir.path().join("own.jsonl"), dir.path().join("demo.telemetry.jsonl"))
        .expect("restored");
    assert_eq!(export().status.code(), Some(0));
}

/// The Python `mcap` package reads every message of a simulated run's file, and a killed
/// run's file up to its cut (tests/peers/mcap_read.py).
#[test]
#[ignore = "needs the Python mcap package (tests/peers/requirements.txt): .ci/run installs it into target/peers; then cargo test --test integration peers -- --ignored"]
fn peers_the_python_mcap_reader_reads_every_message() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (journal, live) = (dir.path().join("p.journal.jsonl"), dir.path().join("p.mcap"));
    let out = furrow(&["sim", MISSION, "--journal", path(&journal), "--mcap", path(&live)], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let (topics, _) = messages(&live);
    let counts: BTreeMap<&str, usize> = topics.iter().map(|(t, m)| (t.as_str(), m.len())).collect();
    let script = Path::new(crate::support::ROOT).join("tests/peers/mcap_read.py");
    let read = |file: &Path, mode: &str| {
        let out = std::process::Command::new(crate::amiga::peers_python())
            .arg(&script)
            .arg(file)
            .arg(mode)
            .output()
            .expect("python runs");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        serde_json::from_str::<serde_json::Value>(&text).expect("the script's JSON")
    };
    let whole = read(&live, "whole");
    for (topic, n) in &counts {
        assert_eq!(whole["counts"][topic], *n, "{topic}: {whole}");
        assert_eq!(whole["summary_counts"][topic], *n, "{topic}: {whole}");
    }
    for (topic, schema, _) in TOPICS {
        if counts.contains_key(topic) {
            assert_eq!(whole["schemas"][topic], *schema);
        }
    }
    assert_eq!(whole["in_time_order"], true);
    // A cut file: every message before the cut, then the reader's error.
    let bytes = std::fs::read(&live).expect("read");
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("cut");
    let partial = read(&cut, "partial");
    assert_eq!(partial["error"], true, "{partial}");
    let read_before_cut = partial["messages"].as_u64().expect("a count");
    assert!(read_before_cut > 1000, "{partial}");
    // A killed run's file: as many messages as the Rust reader finds before the cut.
    let killed = killed_run(dir.path());
    let (topics, _) = messages(&killed);
    let partial = read(&killed, "partial");
    assert_eq!(partial["error"], true, "{partial}");
    assert_eq!(partial["messages"], topics.values().map(Vec::len).sum::<usize>(), "{partial}");
}
