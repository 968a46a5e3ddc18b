//! The mission pipeline on a 1,000-sample mission on the paper's field: parsing, checking
//! (parse + analyze) and compiling into a program; and checking 10,000 and 100,000 samples in
//! either syntax, which must grow linearly (issue 13: 100,000 YAML samples took 794 s). Each
//! iteration checks its result.

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use furrow::mission::{self, Source, dsl};
use furrow::program;

const FIXTURE: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/benches/fixtures/paper-65-1000.mission");

fn pipeline(c: &mut Criterion) {
    let text = std::fs::read_to_string(FIXTURE).expect("fixture");
    let source = Source::new(Path::new(FIXTURE), text);
    c.bench_function("mission/parse-1000-samples", |b| {
        b.iter(|| {
            let (file, errors) = dsl::parse(black_box(&source));
            assert!(errors.is_empty() && file.lines.len() > 1000);
            file
        })
    });
    c.bench_function("mission/check-1000-samples", |b| {
        b.iter(|| {
            let checked = mission::check(black_box(source.clone()));
            assert_eq!(checked.mission.as_ref().map(|m| m.samples.len()), Some(1000));
            checked
        })
    });
    let m = mission::check(source.clone()).mission.expect("the fixture is clean");
    c.bench_function("program/compile-1000-samples", |b| {
        b.iter(|| {
            let p = program::compile(black_box(&m));
            assert_eq!(p.totals.planned, 1000);
            p
        })
    });
    let mut nearest = m.clone();
    nearest.order = mission::Order::Nearest;
    c.bench_function("program/compile-1000-samples-nearest", |b| {
        b.iter(|| {
            let p = program::compile(black_box(&nearest));
            assert_eq!(p.totals.planned, 1000);
            p
        })
    });
}

/// `n` distinct samples on the paper's field, in the mission language and in YAML.
fn many_samples(n: usize) -> (String, String) {
    let mut dsl =
        String::from("mission \"many\" on field \"paper-65\"\nstart at lane 32, 0 m, heading up\n");
    let mut yaml = String::from(
        "mission: many\nfield: paper-65\nstart: { lane: 32, y_m: 0.0, heading: up }\nsamples:\n",
    );
    for i in 0..n {
        let (row, y_mm) = (i % 65 + 1, i / 65);
        let y = format!("{}.{:03}", y_mm / 1000, y_mm % 1000);
        writeln!(dsl, "sample row {row} at {y} m").expect("string");
        writeln!(yaml, "  - {{ row: {row}, y_m: {y} }}").expect("string");
    }
    (dsl, yaml)
}

fn large(c: &mut Criterion) {
    let mut group = c.benchmark_group("mission/check-large");
    group.sample_size(10);
    for n in [10_000, 100_000] {
        let (dsl, yaml) = many_samples(n);
        for (name, source) in
            [("dsl", Source::new("many.mission", dsl)), ("yaml", Source::new("many.yaml", yaml))]
        {
            group.bench_function(format!("{name}-{n}-samples"), |b| {
                b.iter(|| {
                    let checked = mission::check(black_box(source.clone()));
                    assert_eq!(checked.mission.as_ref().map(|m| m.samples.len()), Some(n));
                    checked
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, pipeline, large);
criterion_main!(benches);
