//! The mission pipeline on a 1,000-sample mission on the paper's field: parsing, checking
//! (parse + analyze) and compiling into a program. Each iteration checks its result.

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

criterion_group!(benches, pipeline);
criterion_main!(benches);
