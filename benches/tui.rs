//! The terminal UI: drawing one whole frame at 120x40 (the budget: median <= 1 ms),
//! from a snapshot of a real run part way through, on the bundled iowa-corn mission and on a
//! 1,000-sample mission of the paper's field (a thousand sample symbols on the map).

use std::path::Path;
use std::sync::mpsc;

use criterion::{Criterion, criterion_group, criterion_main};
use furrow::live::{AfterReplay, Drive, LiveOptions, LiveRun, RunCommand, Update};
use furrow::mission;
use furrow::sim::SimConfig;
use furrow::sim::journal::{Header, Journal};
use furrow::tui::{App, UiEvent};
use ratatui::Terminal;
use ratatui::backend::TestBackend;

/// The UI of `path` as it looks after its second sample, fed by a real live run.
fn app_after_two_samples(path: &str) -> App {
    let checked = mission::check_file(Path::new(path));
    let m = checked.mission.unwrap_or_else(|| panic!("{path}: {:#?}", checked.diagnostics));
    let dir = tempfile::tempdir().expect("tempdir");
    let header = Header::new(&m.name, Path::new(path), &checked.source.text, 1);
    let journal = Journal::create(&dir.path().join("bench.jsonl"), &header).expect("journal");
    let (tx, rx) = mpsc::channel();
    let (updates, seen) = mpsc::channel();
    let commands = tx.clone();
    let watch = move |update: Update| {
        // Stop the run once the third trip is under way (a snapshot shows it).
        if matches!(&update, Update::Log(_, t) if t.starts_with("sample 2/")) {
            let _ = commands.send(RunCommand::Pause);
        }
        if matches!(&update, Update::Snapshot(s) if s.paused) {
            let _ = commands.send(RunCommand::Detach(furrow::sim::Detach::Quit));
        }
        let _ = updates.send(update);
    };
    let options = LiveOptions { speed: 0.0, fps: 1000.0, after_replay: AfterReplay::Go };
    let run = LiveRun::start(
        (tx, rx),
        m.clone(),
        SimConfig::default(),
        journal,
        options,
        Drive::Simulator,
        watch,
    );
    let mut app = App::for_mission(&m);
    for update in seen {
        if !matches!(update, Update::Finished(_)) {
            app.update(UiEvent::Run(update));
        }
    }
    run.join().expect("the run ends");
    app
}

fn frame(c: &mut Criterion) {
    for (name, path) in [
        ("iowa-corn", "missions/iowa-corn.mission"),
        ("paper-65-1000-samples", "benches/fixtures/paper-65-1000.mission"),
    ] {
        let app = app_after_two_samples(path);
        let mut terminal = Terminal::new(TestBackend::new(120, 40)).expect("terminal");
        c.bench_function(&format!("tui/frame-120x40/{name}"), |b| {
            b.iter(|| {
                terminal.draw(|f| f.render_widget(&app, f.area())).expect("draws");
            })
        });
        let text = terminal.backend().to_string();
        assert!(text.contains("row position") && text.contains("samples 2 of"), "{text}");
    }
}

criterion_group!(benches, frame);
criterion_main!(benches);
