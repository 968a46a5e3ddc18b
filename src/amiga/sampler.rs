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
//!
//! Placeholders are replaced verbatim, so none may stand inside code that an interpreter's
//! `-c` or `-e` runs (`[/bin/sh, -c, "echo {label}"]`): a label `a-$(touch x)` would run
//! `touch`. Such a script reads `$FURROW_SAMPLE_LABEL`, or takes the placeholders as its
//! arguments after the script (`[/bin/sh, -c, 'echo "$1"', sample, "{label}"]`), where they stay
//! data. And the program is checked (found, a file, executable) before the robot moves.

use std::io::Read;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::field::limits::printable;
use crate::sim::SampleSite;

/// The placeholders an argument may hold.
const PLACEHOLDERS: [&str; 6] = ["index", "label", "row", "y_m", "x_m", "yaw_deg"];
/// Programs that run an argument as code, with the option that takes it: a placeholder there
/// would be code.
const INTERPRETERS: [(&str, char); 14] = [
    ("sh", 'c'),
    ("bash", 'c'),
    ("dash", 'c'),
    ("zsh", 'c'),
    ("ksh", 'c'),
    ("mksh", 'c'),
    ("ash", 'c'),
    ("busybox", 'c'),
    ("fish", 'c'),
    ("python", 'c'),
    ("python3", 'c'),
    ("perl", 'e'),
    ("ruby", 'e'),
    ("node", 'e'),
];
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
        if let Some((script, name)) = placeholder_in_code(&program, &args) {
            return Err(format!(
                "sample.command: `{{{name}}}` is inside the code `{}` runs (`{}`): it is \
                 replaced verbatim, so a label like `a-$(touch x)` would run as code. Read it \
                 from the environment (`$FURROW_SAMPLE_{}`), or pass it after the code as an \
                 argument (`[/bin/sh, -c, 'arm \"$1\"', sample, \"{{{name}}}\"]`)",
                program.display(),
                script.escape_debug(),
                name.to_uppercase()
            ));
        }
        Ok(Sampler { program, args, timeout })
    }

    /// Whether the program can run: found (on `PATH`, for a bare name), a file and
    /// executable. The check before the first motion: a robot that drove the whole field to
    /// fail every sample has wasted the run.
    pub fn check(&self) -> Result<(), String> {
        let shown = self.program.display();
        let path = if self.program.components().count() > 1 || self.program.is_absolute() {
            self.program.clone()
        } else {
            let dirs = std::env::var_os("PATH").unwrap_or_default();
            let found = std::env::split_paths(&dirs)
                .map(|d| d.join(&self.program))
                .find(|p| p.is_file() && executable(p));
            found.ok_or_else(|| {
                format!(
                    "sample.command: `{shown}` is not found on PATH; write its path (a \
                     relative one, like arm/sample, is taken from the robot file's directory)"
                )
            })?
        };
        let meta = std::fs::metadata(&path).map_err(|e| {
            format!(
                "sample.command: {} cannot be run: {e}; write the path of the arm's program (a \
                 relative one is taken from the robot file's directory)",
                path.display()
            )
        })?;
        if !meta.is_file() {
            return Err(format!("sample.command: {} is not a file", path.display()));
        }
        if !executable(&path) {
            return Err(format!(
                "sample.command: {} is not executable (chmod +x {0})",
                path.display()
            ));
        }
        Ok(())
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
            // The program's words go to the terminal: no escapes, no controls.
            .map(|l| printable(l.trim(), 200));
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

/// Whether this process may execute `path`.
fn executable(path: &Path) -> bool {
    rustix::fs::access(path, rustix::fs::Access::EXEC_OK).is_ok()
}

/// The code argument of an interpreter in `program args` that holds a placeholder, with the
/// placeholder. The interpreter is the program or, after `env`, `sudo`, `busybox` and the
/// like, an argument; its code is the word after its code option (`-c`, `-ec`, `-lc`, `-e`),
/// which comes before its first operand.
fn placeholder_in_code<'a>(program: &Path, args: &'a [String]) -> Option<(&'a str, &'a str)> {
    let program = program.to_str().unwrap_or_default();
    let words = args.iter().enumerate().map(|(i, a)| (a.as_str(), i + 1));
    for (word, options_from) in std::iter::once((program, 0)).chain(words) {
        let Some(flag) = code_option(word) else { continue };
        for (i, option) in args.iter().enumerate().skip(options_from) {
            if option == "--" || !option.starts_with('-') {
                break;
            }
            if !option.starts_with("--") && option[1..].contains(flag) {
                let script = args.get(i + 1)?;
                if let Some(name) = placeholders(script).next() {
                    return Some((script, name));
                }
                break;
            }
        }
    }
    None
}

/// The option with which `program` (a path or a name) runs code given as an argument, if it
/// is an interpreter (`python3.11` is `python`'s family).
fn code_option(program: &str) -> Option<char> {
    let base = program.rsplit('/').next().unwrap_or(program);
    let family = base.trim_end_matches(|c: char| c.is_ascii_digit() || c == '.');
    INTERPRETERS.iter().find(|(name, _)| *name == base || *name == family).map(|&(_, flag)| flag)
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

    fn command(words: &[&str]) -> Result<Sampler, String> {
        let args = words[1..].iter().map(|w| w.to_string()).collect();
        Sampler::new(words[0].into(), args, Duration::from_secs(1))
    }

    #[test]
    fn a_placeholder_inside_a_shells_script_is_refused() {
        for words in [
            &["/bin/sh", "-c", "echo sampling {label} >&2"][..],
            &["sh", "-ec", "arm --row {row}"],
            &["bash", "--norc", "-c", "arm {y_m}"],
            &["/usr/bin/env", "FOO=1", "sh", "-c", "arm {row}"],
            &["busybox", "sh", "-c", "arm {row}"],
            &["python3.11", "-c", "print('{label}')"],
            &["perl", "-le", "print {index}"],
        ] {
            let e = command(words).expect_err(&words.join(" "));
            assert!(e.contains("is inside the code") && e.contains("$FURROW_SAMPLE_"), "{e}");
        }
        let e = command(&["/bin/sh", "-c", "echo {label}"]).expect_err("refused");
        assert!(e.contains("`{label}`") && e.contains("$FURROW_SAMPLE_LABEL"), "{e}");
        // As arguments after the script, in a script file, to a program that is no
        // interpreter, or a shell's own braces: data, not code.
        for words in [
            &["/bin/sh", "-c", "echo \"$1\" >&2", "sample", "{label}"][..],
            &["/bin/sh", "arm.sh", "{label}"],
            &["sh", "-c", "echo ${HOME}; { arm; }"],
            &["sh", "--", "-c", "{row}"],
            &["arm", "-c", "{label}"],
        ] {
            assert!(command(words).is_ok(), "{words:?}");
        }
    }

    #[test]
    fn a_label_passed_as_an_argument_to_a_shell_stays_data() {
        let dir = tempfile::tempdir().expect("a directory");
        let out = dir.path().join("out");
        let script = format!("cd '{}' && printf %s \"$1\" > out", dir.path().display());
        let args = vec!["-c".into(), script, "sample".into(), "{label}".into()];
        let sampler = Sampler::new("/bin/sh".into(), args, Duration::from_secs(5)).expect("valid");
        let mut hostile = site();
        hostile.label = Some("a-$(touch pwned)");
        assert_eq!(sampler.take(&hostile), Ok(()));
        assert_eq!(std::fs::read_to_string(out).expect("written"), "a-$(touch pwned)");
        assert!(!dir.path().join("pwned").exists());
    }

    #[test]
    fn a_missing_or_unexecutable_sample_program_is_found_before_the_run() {
        let dir = tempfile::tempdir().expect("a directory");
        let plain = dir.path().join("arm.txt");
        std::fs::write(&plain, "#!/bin/sh\n").expect("written");
        let check = |program: &Path| {
            Sampler::new(program.into(), vec![], Duration::from_secs(1)).expect("valid").check()
        };
        let e = check(Path::new("/no/such/arm")).expect_err("missing");
        assert!(e.contains("/no/such/arm cannot be run") && e.contains("No such file"), "{e}");
        let e = check(dir.path()).expect_err("a directory");
        assert!(e.contains("is not a file"), "{e}");
        let e = check(&plain).expect_err("not executable");
        assert!(e.contains("is not executable (chmod +x"), "{e}");
        let e = check(Path::new("no-such-arm-program")).expect_err("not on PATH");
        assert!(e.contains("`no-such-arm-program` is not found on PATH"), "{e}");
        assert_eq!(check(Path::new("/bin/sh")), Ok(()));
        assert_eq!(check(Path::new("sh")), Ok(()));
    }

    #[test]
    fn a_programs_error_line_is_printed_without_its_terminal_escapes() {
        let e = sh(r"printf '\033[31mE-stop\033[0m \007pressed\n' >&2; exit 1", 5000).take(&site());
        assert_eq!(e, Err("/bin/sh exited with status 1: E-stop \\u{7}pressed".into()));
    }
}
