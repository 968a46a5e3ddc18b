//! The sample action on a real robot: the arm is not part of the Amiga's API, so a robot
//! file names a program that takes a sample. furrow runs it with the robot at rest at the
//! sample, waits for it at most its timeout, and takes exit status 0 as sampled; anything
//! else fails the sample (and the mission's `on_sample_failure` policy applies: a retry, then
//! skip or abort).
//!
//! The program learns the sample from its arguments, where `{index}`, `{label}`, `{row}`,
//! `{y_m}`, `{x_m}` and `{yaw_deg}` are replaced, and from its environment
//! (`FURROW_SAMPLE_INDEX`, `FURROW_SAMPLE_LABEL`, `FURROW_SAMPLE_ROW`, `FURROW_SAMPLE_Y_M`,
//! `FURROW_SAMPLE_X_M`, `FURROW_SAMPLE_YAW_DEG`: the pose in the field frame). Its standard
//! input is empty and its standard output discarded (the terminal is the UI's); the last line
//! of its standard error is the failure's reason.

use std::io::Read;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::sim::SampleSite;

/// The placeholders an argument may hold.
const PLACEHOLDERS: [&str; 6] = ["index", "label", "row", "y_m", "x_m", "yaw_deg"];
/// How much of the program's standard error is kept.
const STDERR_KEPT: usize = 4096;

/// A program that takes a sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampler {
    program: PathBuf,
    args: Vec<String>,
    timeout: Duration,
}

impl Sampler {
    /// `program` run with `args` (placeholders checked here), given `timeout` per sample.
    pub fn new(program: PathBuf, args: Vec<String>, timeout: Duration) -> Result<Sampler, String> {
        for arg in &args {
            for name in placeholders(arg) {
                if !PLACEHOLDERS.contains(&name) {
                    return Err(format!(
                        "sample.command: `{{{}}}` is not a placeholder; write one of {}",
                        name.escape_debug(),
                        PLACEHOLDERS.map(|p| format!("{{{p}}}")).join(", ")
                    ));
                }
            }
        }
        Ok(Sampler { program, args, timeout })
    }

    pub fn program(&self) -> &Path {
        &self.program
    }

    /// Runs the program for the sample at `site`; `Err` says why the sample failed.
    pub fn take(&self, site: &SampleSite<'_>) -> Result<(), String> {
        let values = values(site);
        let value = |name: &str| values.iter().find(|(n, _)| *n == name).map(|(_, v)| v.clone());
        let args: Vec<String> = self.args.iter().map(|a| fill(a, &value)).collect();
        let mut command = Command::new(&self.program);
        command.args(&args).stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::piped());
        // Its own process group, so a timeout kills whatever it started too.
        command.process_group(0);
        for (name, v) in &values {
            command.env(format!("FURROW_SAMPLE_{}", name.to_uppercase()), v);
        }
        let shown = self.program.display();
        let mut child = command.spawn().map_err(|e| format!("cannot run {shown}: {e}"))?;
        // Read standard error as it comes, so a chatty program never blocks on a full pipe.
        let (kept_tx, kept_rx) = std::sync::mpsc::channel();
        if let Some(mut stderr) = child.stderr.take() {
            std::thread::spawn(move || {
                let mut kept = Vec::new();
                let mut chunk = [0u8; 1024];
                while let Ok(n @ 1..) = stderr.read(&mut chunk) {
                    kept.extend_from_slice(&chunk[..n]);
                    if kept.len() > STDERR_KEPT {
                        kept.drain(..kept.len() - STDERR_KEPT);
                    }
                }
                let _ = kept_tx.send(kept);
            });
        }
        let started = Instant::now();
        let status = loop {
            match child.try_wait() {
                Ok(Some(status)) => break Ok(status),
                Ok(None) if started.elapsed() >= self.timeout => {
                    kill_group(child.id());
                    let _ = child.kill();
                    let _ = child.wait();
                    break Err(format!(
                        "{shown} did not finish within {:.1} s; it was killed",
                        self.timeout.as_secs_f64()
                    ));
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(10)),
                Err(e) => break Err(format!("cannot wait for {shown}: {e}")),
            }
        };
        // A grandchild that left the group may hold the pipe open: wait for it only a moment.
        let stderr = kept_rx.recv_timeout(Duration::from_secs(1)).unwrap_or_default();
        let last_line = String::from_utf8_lossy(&stderr)
            .lines()
            .rev()
            .find(|l| !l.trim().is_empty())
            .map(|l| l.trim().chars().take(200).collect::<String>());
        let status = status?;
        if status.success() {
            return Ok(());
        }
        let how = match status.code() {
            Some(code) => format!("exited with status {code}"),
            None => "was killed by a signal".to_string(),
        };
        Err(match last_line {
            Some(line) => format!("{shown} {how}: {line}"),
            None => format!("{shown} {how}"),
        })
    }
}

/// Kills the process group `pid` leads.
fn kill_group(pid: u32) {
    if let Some(pid) = i32::try_from(pid).ok().and_then(rustix::process::Pid::from_raw) {
        let _ = rustix::process::kill_process_group(pid, rustix::process::Signal::KILL);
    }
}

/// The placeholders' values for a sample.
fn values(site: &SampleSite<'_>) -> [(&'static str, String); 6] {
    let pose = site.pose_in_field;
    [
        ("index", site.index.to_string()),
        ("label", site.label.unwrap_or("").to_string()),
        ("row", site.row.to_string()),
        ("y_m", format!("{:.3}", site.y_m)),
        ("x_m", format!("{:.3}", pose.x_m)),
        ("yaw_deg", format!("{:.1}", pose.yaw_rad.to_degrees())),
    ]
}

/// The `{name}`s in `arg` (a name of lower-case letters and `_`: a shell's `{ ...; }` or
/// `${HOME}` is no placeholder).
fn placeholders(arg: &str) -> impl Iterator<Item = &str> {
    arg.split('{').skip(1).filter_map(|rest| {
        let (name, _) = rest.split_once('}')?;
        let word = !name.is_empty() && name.chars().all(|c| c.is_ascii_lowercase() || c == '_');
        word.then_some(name)
    })
}

/// `arg` with its placeholders replaced.
fn fill(arg: &str, value: &dyn Fn(&str) -> Option<String>) -> String {
    let mut out = String::new();
    let mut rest = arg;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let after = &rest[open + 1..];
        match after.split_once('}').and_then(|(name, tail)| Some((value(name)?, tail))) {
            Some((v, tail)) => {
                out.push_str(&v);
                rest = tail;
            }
            None => {
                out.push('{');
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::FieldPose;

    fn site() -> SampleSite<'static> {
        let pose_in_field =
            FieldPose { x_m: 2.28, y_m: 10.0, yaw_rad: std::f64::consts::FRAC_PI_2 };
        SampleSite { index: 3, label: Some("A-3"), row: 2, y_m: 10.0, pose_in_field }
    }

    fn sh(script: &str, timeout_ms: u64) -> Sampler {
        let args = vec![
            "-c".to_string(),
            script.to_string(),
            "sampler".into(),
            "{row}".into(),
            "{y_m}".into(),
        ];
        Sampler::new("/bin/sh".into(), args, Duration::from_millis(timeout_ms)).expect("valid")
    }

    #[test]
    fn the_program_gets_the_sample_in_its_arguments_and_environment() {
        let script = r#"[ "$1" = 2 ] && [ "$2" = 10.000 ] && [ "$FURROW_SAMPLE_LABEL" = A-3 ] && [ "$FURROW_SAMPLE_YAW_DEG" = 90.0 ] || { echo "got $1 $2 $FURROW_SAMPLE_LABEL" >&2; exit 3; }"#;
        assert_eq!(sh(script, 5000).take(&site()), Ok(()));
    }

    #[test]
    fn a_failing_program_fails_the_sample_with_its_last_error_line() {
        let e = sh("echo first >&2; echo 'arm jammed' >&2; exit 4", 5000).take(&site());
        assert_eq!(e, Err("/bin/sh exited with status 4: arm jammed".into()));
    }

    #[test]
    fn a_program_past_its_timeout_is_killed() {
        let started = Instant::now();
        let e = sh("sleep 30", 200).take(&site()).expect_err("timed out");
        assert!(e.contains("did not finish within 0.2 s"), "{e}");
        assert!(started.elapsed() < Duration::from_secs(10));
    }

    #[test]
    fn a_missing_program_and_an_unknown_placeholder_are_named() {
        let missing = Sampler::new("/no/such/arm".into(), vec![], Duration::from_secs(1));
        let e = missing.expect("valid").take(&site()).expect_err("cannot run");
        assert!(e.starts_with("cannot run /no/such/arm"), "{e}");
        let e = Sampler::new("x".into(), vec!["{rwo}".into()], Duration::from_secs(1));
        assert!(e.expect_err("unknown").contains("`{rwo}` is not a placeholder"));
    }

    #[test]
    fn placeholders_fill_and_other_braces_stay() {
        let value = |n: &str| (n == "row").then(|| "7".to_string());
        assert_eq!(fill("r{row}-{x}{", &value), "r7-{x}{");
    }
}
