//! End to end in a real terminal: the `furrow` binary inside tmux, driven with `send-keys`
//! and read with `capture-pane`, the way an operator would over SSH.

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use crate::support::ROOT;

/// A tmux server of this test's own (its own socket, no user configuration).
struct Tmux {
    socket: String,
}

impl Tmux {
    /// A server named after the test, so tests running side by side do not meet.
    fn start(test: &str, width: u16, height: u16) -> Tmux {
        let tmux = Tmux { socket: format!("furrow-{test}-{}", std::process::id()) };
        let (w, h) = (width.to_string(), height.to_string());
        let started = tmux.run(&[
            "new-session",
            "-d",
            "-s",
            "e2e",
            "-x",
            &w,
            "-y",
            &h,
            "env",
            "PS1=$ ",
            "sh",
        ]);
        assert!(
            started.status.success(),
            "tmux starts: {}",
            String::from_utf8_lossy(&started.stderr)
        );
        tmux
    }

    fn run(&self, args: &[&str]) -> Output {
        Command::new("tmux")
            .args(["-L", &self.socket, "-f", "/dev/null"])
            .args(args)
            .output()
            .unwrap_or_else(|e| panic!("tmux is needed for this test ({e}); .ci/run installs it"))
    }

    /// Types `furrow run` of the demo mission into the shell, then the exit code's echo
    /// (split, so the typed command does not show the marker itself).
    fn furrow_run(&self, journal: &Path) {
        let command = format!(
            "cd {ROOT} && {} run missions/demo.mission --journal {}; echo furrow''-exit=$?",
            env!("CARGO_BIN_EXE_furrow"),
            journal.display()
        );
        self.keys(&[&command, "Enter"]);
    }

    fn keys(&self, keys: &[&str]) {
        let mut args = vec!["send-keys", "-t", "e2e"];
        args.extend_from_slice(keys);
        assert!(self.run(&args).status.success());
    }

    fn screen(&self) -> String {
        String::from_utf8_lossy(&self.run(&["capture-pane", "-p", "-t", "e2e"]).stdout).into_owned()
    }

    /// Waits until the screen shows `what` (or says what it showed instead).
    fn wait_for(&self, what: &str) -> String {
        let started = Instant::now();
        loop {
            let screen = self.screen();
            if screen.contains(what) {
                return screen;
            }
            assert!(
                started.elapsed() < Duration::from_secs(30),
                "the screen never showed {what:?}; it shows:\n{screen}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    fn wait_for_not(&self, what: &str) -> String {
        let started = Instant::now();
        loop {
            let screen = self.screen();
            if !screen.contains(what) {
                return screen;
            }
            assert!(started.elapsed() < Duration::from_secs(30), "{what:?} stays:\n{screen}");
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    fn resize(&self, width: u16, height: u16) {
        let (w, h) = (width.to_string(), height.to_string());
        assert!(self.run(&["resize-window", "-t", "e2e", "-x", &w, "-y", &h]).status.success());
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.run(&["kill-server"]);
    }
}

/// The pid of the process whose command line holds `marker`.
fn pid_with(marker: &str) -> Option<u32> {
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|entry| {
        let pid: u32 = entry.file_name().to_str()?.parse().ok()?;
        let cmdline = std::fs::read(entry.path().join("cmdline")).ok()?;
        let cmdline = String::from_utf8_lossy(&cmdline);
        (cmdline.starts_with(env!("CARGO_BIN_EXE_furrow")) && cmdline.contains(marker))
            .then_some(pid)
    })
}

/// User plus system processor time of a process, in clock ticks.
fn cpu_ticks(pid: u32) -> u64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).expect("stat");
    // Fields after the command name (which is in parentheses): utime is the 12th, stime 13th.
    let rest = &stat[stat.rfind(')').expect("comm") + 2..];
    let fields: Vec<&str> = rest.split(' ').collect();
    fields[11].parse::<u64>().expect("utime") + fields[12].parse::<u64>().expect("stime")
}

/// The journal's last operator lines: a pause, then the detach `why`.
pub fn paused_then_left(journal: &str, why: &str) -> bool {
    let operator: Vec<&str> =
        journal.lines().filter(|l| l.starts_with("{\"kind\":\"operator\"")).collect();
    let detach = format!("\"command\":\"detach\",\"why\":\"{why}\"");
    matches!(operator.as_slice(), [.., pause, left]
        if pause.contains("\"command\":\"pause\"") && left.contains(&detach))
}

#[test]
fn the_ui_runs_a_mission_in_a_real_terminal() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = dir.path().join("e2e.journal.jsonl");
    let tmux = Tmux::start("ui", 100, 30);
    tmux.furrow_run(&journal);
    let screen = tmux.wait_for("row position");
    assert!(screen.contains("demo | demo-8 | astar"), "{screen}");
    assert!(screen.contains("[RUNNING]"), "{screen}");
    let screen = tmux.wait_for("lane 2 of 8 (between rows 2 and 3)");
    assert!(screen.contains("current action") && screen.contains("plan statistics"), "{screen}");

    tmux.keys(&["Space"]);
    tmux.wait_for("[PAUSED]");
    tmux.wait_for("operator: pause");
    // Paused, the UI and the run block: almost no processor time (a loose bound here; the
    // README gives the measured figure).
    let pid = pid_with(&journal.display().to_string()).expect("the furrow process");
    let before = cpu_ticks(pid);
    std::thread::sleep(Duration::from_secs(2));
    let used = cpu_ticks(pid) - before;
    assert!(used <= 20, "a paused UI used {used} ticks in 2 s");

    tmux.keys(&["Space"]);
    tmux.wait_for("[RUNNING]");
    tmux.keys(&["?"]);
    tmux.wait_for("keys (Esc closes)");
    tmux.keys(&["Escape"]);
    tmux.wait_for_not("keys (Esc closes)");

    tmux.resize(40, 10);
    tmux.wait_for("terminal too small");
    tmux.resize(100, 30);
    tmux.wait_for("row position");

    tmux.keys(&["q"]);
    tmux.wait_for("Quit?");
    tmux.keys(&["y"]);
    let screen = tmux.wait_for("furrow-exit=");
    assert!(screen.contains("furrow-exit=0"), "{screen}");
    assert!(screen.contains("resume with: furrow run missions/demo.mission --resume"), "{screen}");
    // The shell is back, with its prompt, on the main screen.
    let last = screen.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or_default();
    assert_eq!(last.trim(), "$", "{screen}");
    assert!(!screen.contains("row position"), "the UI is gone: {screen}");
    let text = std::fs::read_to_string(Path::new(&journal)).expect("journal");
    assert!(paused_then_left(&text, "quit"), "{text}");
}

#[test]
fn a_hangup_pauses_the_run_journals_it_and_gives_the_terminal_back() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = dir.path().join("hup.journal.jsonl");
    let tmux = Tmux::start("hangup", 100, 30);
    tmux.furrow_run(&journal);
    tmux.wait_for("row position");
    let pid = pid_with(&journal.display().to_string()).expect("the furrow process");
    let hup = Command::new("kill").args(["-HUP", &pid.to_string()]).status();
    assert!(hup.expect("kill runs").success());
    let screen = tmux.wait_for("furrow-exit=");
    assert!(screen.contains("furrow-exit=129"), "{screen}");
    assert!(screen.contains("the terminal hung up"), "{screen}");
    let text = std::fs::read_to_string(&journal).expect("journal");
    assert!(paused_then_left(&text, "hangup"), "{text}");
}

#[test]
fn regression_sigint_or_sigquit_killed_the_ui_leaving_the_terminal_raw() {
    for (signal, code, why) in [("INT", 130, "quit"), ("QUIT", 131, "terminate")] {
        let dir = tempfile::tempdir().expect("tempdir");
        let journal = dir.path().join("sig.journal.jsonl");
        let tmux = Tmux::start(&format!("sig{signal}"), 100, 30);
        tmux.furrow_run(&journal);
        tmux.wait_for("row position");
        let pid = pid_with(&journal.display().to_string()).expect("the furrow process");
        let sent = Command::new("kill").args([&format!("-{signal}"), &pid.to_string()]).status();
        assert!(sent.expect("kill runs").success());
        let screen = tmux.wait_for("furrow-exit=");
        assert!(screen.contains(&format!("furrow-exit={code}")), "SIG{signal}: {screen}");
        assert!(!screen.contains("row position"), "SIG{signal}: the UI is gone: {screen}");
        // The terminal is cooked again: the shell's own settings, echo and canonical input.
        // (`grep -c` counts the raw-mode flags; the typed line shows `cooked=$(`, not this.)
        tmux.keys(&[
            "echo cooked=$(stty -a | tr ' ;' '\\n\\n' | grep -c -x -e -icanon -e -echo)",
            "Enter",
        ]);
        tmux.wait_for("cooked=0");
        let text = std::fs::read_to_string(&journal).expect("journal");
        assert!(paused_then_left(&text, why), "SIG{signal}: {text}");
    }
}
