//! `furrow plan --batch` against bad lines and waiting callers: regression tests.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

use crate::support::{ROOT, furrow, stdout};

const QUERY: &str = r#"{"start":{"lane":3,"y":10.5,"heading":"up"},"goal":{"row":12,"y":45}}"#;

fn answers(out: &std::process::Output) -> Vec<serde_json::Value> {
    stdout(out).lines().map(|l| serde_json::from_str(l).expect("an answer is JSON")).collect()
}

#[test]
fn regression_one_invalid_utf8_line_aborted_the_batch() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("q.jsonl");
    let mut bytes = format!("{QUERY}\n").into_bytes();
    bytes.extend_from_slice(b"{\"start\xff\xfe\n");
    bytes.extend_from_slice(format!("{QUERY}\n").as_bytes());
    std::fs::write(&file, bytes).expect("batch");
    let out =
        furrow(&["plan", "--field", "paper-65", "--batch", file.to_str().expect("utf-8")], "");
    assert_eq!(out.status.code(), Some(0), "{}", crate::support::stderr(&out));
    let answers = answers(&out);
    assert_eq!(answers.len(), 3, "every line answered");
    assert_eq!(answers[0]["ok"], true);
    assert_eq!(answers[1]["ok"], false);
    let error = answers[1]["error"].as_str().expect("error");
    assert!(error.starts_with("line 2, column 8: malformed query: not UTF-8"), "{error}");
    assert_eq!(answers[2]["ok"], true, "the batch goes on");
}

#[test]
fn regression_an_endless_line_grew_without_bound() {
    // A 3 MiB line without a newline, then a query: the long line is one malformed answer
    // (read in bounded memory), and the query after it is answered.
    let long = "x".repeat(3 << 20);
    let out =
        furrow(&["plan", "--field", "paper-65", "--batch", "-"], &format!("{long}\n{QUERY}\n"));
    let answers = answers(&out);
    assert_eq!(answers.len(), 2);
    assert!(answers[0]["error"].as_str().expect("error").contains("longer than 1 MiB"));
    assert_eq!(answers[1]["ok"], true);
}

#[test]
fn regression_plan_batch_on_a_pipe_did_not_flush_per_answer() {
    // One query written, stdin left open: the answer must come before any more input.
    let mut child = Command::new(env!("CARGO_BIN_EXE_furrow"))
        .args(["plan", "--field", "paper-65", "--batch", "-"])
        .current_dir(ROOT)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("furrow runs");
    let mut stdin = child.stdin.take().expect("stdin");
    writeln!(stdin, "{QUERY}").expect("query written");
    stdin.flush().expect("flushed");
    let stdout = child.stdout.take().expect("stdout");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = BufReader::new(stdout).read_line(&mut line);
        let _ = tx.send(line);
    });
    // Bounded: if no answer comes, the test fails after 30 s instead of hanging.
    let line = rx.recv_timeout(std::time::Duration::from_secs(30));
    drop(stdin);
    let _ = child.wait();
    let line = line.expect("an answer while stdin is still open");
    assert!(line.starts_with("{\"ok\":true"), "{line}");
}
