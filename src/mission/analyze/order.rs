//! A mission's sequences and budget, checked against its samples: each label names one
//! sample, each sample is in one sequence at most, `order as listed` keeps every sequence,
//! a budget is a time or a distance in range.

use std::collections::{HashMap, HashSet};

use super::{Analyzer, K};
use crate::mission::raw::{BudgetUnit, RawBudget, RawMission, TourKey};
use crate::mission::source::Spanned;
use crate::mission::{Budget, Order, Sample, Sequence, did_you_mean};
use crate::planner::tour::TourOptions;

/// Labels are suggested (did you mean) among at most this many: each suggestion compares
/// the label with every other.
const SUGGEST_AMONG: usize = 10_000;

/// The most a budget may be: a week of driving, or 1,000 km.
const MOST_BUDGET_S: f64 = 7.0 * 24.0 * 3600.0;
const MOST_BUDGET_M: f64 = 1_000_000.0;

/// The most rounds of local search a tour may take: 100,000 rounds of 500 samples take
/// minutes.
const MOST_ROUNDS: i64 = 100_000;

impl Analyzer<'_> {
    /// The sequences of `raw` over `samples` (`order`: the mission's, if it is known).
    pub(super) fn sequences(
        &mut self,
        raw: &RawMission,
        samples: &[Sample],
        order: Option<Order>,
    ) -> Vec<Sequence> {
        let mut by_label: HashMap<&str, Vec<usize>> = HashMap::new();
        for (i, s) in samples.iter().enumerate() {
            if let Some(label) = &s.label {
                by_label.entry(label.as_str()).or_default().push(i);
            }
        }
        // Labels of samples written but not checked (a GPS point off the field, a row that
        // does not exist): the sample has its own error, and still owns its label.
        let written: HashSet<&str> = raw
            .samples
            .iter()
            .filter_map(|s| s.value.label.as_ref().map(|l| l.value.as_str()))
            .collect();
        let labels: Vec<&str> = if by_label.len() <= SUGGEST_AMONG {
            let mut labels: Vec<&str> = by_label.keys().copied().collect();
            labels.sort_unstable();
            labels
        } else {
            Vec::new()
        };
        // The line of the sequence that named each sample.
        let mut named: HashMap<usize, usize> = HashMap::new();
        let mut sequences = Vec::with_capacity(raw.sequences.len());
        for q in &raw.sequences {
            let line = self.source.line_col(q.span.offset).0;
            let mut seq = Vec::with_capacity(q.value.labels.len());
            for label in &q.value.labels {
                let Some(found) = by_label.get(label.value.as_str()) else {
                    if written.contains(label.value.as_str()) {
                        continue;
                    }
                    let suggestion = did_you_mean(&label.value, &labels).map(str::to_string);
                    self.error(
                        label.span,
                        K::UnknownLabel { label: label.value.clone(), suggestion },
                    );
                    continue;
                };
                let &[i] = found.as_slice() else {
                    let (name, count) = (label.value.clone(), found.len());
                    self.error(label.span, K::AmbiguousLabel { label: name, count });
                    continue;
                };
                if let Some(&first_line) = named.get(&i) {
                    let name = label.value.clone();
                    self.error(label.span, K::SequencedTwice { label: name, first_line });
                    continue;
                }
                named.insert(i, line);
                seq.push(i);
            }
            if order == Some(Order::AsListed) {
                self.listed_keeps(q.span, &seq, samples);
            }
            sequences.push(Sequence { samples: seq, first: q.value.first });
        }
        if order == Some(Order::AsListed) {
            self.listed_puts_first(raw, &sequences, samples);
        }
        sequences
    }

    /// With `order as listed`, a sequence's samples must be listed in its order.
    fn listed_keeps(&mut self, span: crate::mission::Span, seq: &[usize], samples: &[Sample]) {
        if let Some(w) = seq.windows(2).find(|w| w[1] < w[0]) {
            let name = |i: usize| samples[i].label.clone().unwrap_or_default();
            self.error(span, K::AgainstListing { label: name(w[0]), earlier: name(w[1]) });
        }
    }

    /// With `order as listed`, the samples of `first` sequences must be listed before all
    /// others.
    fn listed_puts_first(&mut self, raw: &RawMission, sequences: &[Sequence], samples: &[Sample]) {
        let mut first = vec![false; samples.len()];
        for q in sequences.iter().filter(|q| q.first) {
            for &i in &q.samples {
                first[i] = true;
            }
        }
        let Some(other) = first.iter().position(|f| !f) else { return };
        let late = sequences
            .iter()
            .zip(&raw.sequences)
            .filter(|(q, _)| q.first)
            .find_map(|(q, written)| Some((q.samples.iter().find(|&&i| i > other)?, written)));
        if let Some((&i, written)) = late {
            let name = |i: usize| match &samples[i].label {
                Some(l) => l.clone(),
                None => format!("row {} at {} m", samples[i].row, samples[i].y_m),
            };
            self.error(written.span, K::AgainstListing { label: name(i), earlier: name(other) });
        }
    }

    /// The budget of `raw`, in seconds or metres.
    pub(super) fn budget(&mut self, raw: &Option<Spanned<RawBudget>>) -> Option<Option<Budget>> {
        let Some(b) = raw else { return Some(None) };
        let value = b.value.amount.value * b.value.unit.scale();
        let (most, budget, limit) = match b.value.unit {
            BudgetUnit::Metres => (
                MOST_BUDGET_M,
                Budget::LengthM(value),
                "a budget is more than 0 and at most 1,000 km",
            ),
            _ => (
                MOST_BUDGET_S,
                Budget::DurationS(value),
                "a budget is more than 0 and at most a week",
            ),
        };
        if !(value > 0.0 && value <= most) {
            let amount = crate::field::number(&b.value.amount.value);
            let value = format!("{amount} {}", b.value.unit.word());
            let help =
                "a time in h, min or s (YAML: max_duration_s), or a distance in m (max_length_m)";
            self.error(b.value.amount.span, K::Limit { what: "the budget", value, limit, help });
            return None;
        }
        Some(Some(budget))
    }

    /// The tour's settings of `raw`, over the defaults (`order`: the mission's, if known).
    pub(super) fn tour(&mut self, raw: &RawMission, order: Option<Order>) -> Option<TourOptions> {
        let mut tour = TourOptions::default();
        let mut ok = true;
        for (key, value) in &raw.tour {
            let (most, what, limit, help) = match key {
                TourKey::Seed => (
                    i64::from(u32::MAX),
                    "the tour's seed",
                    "a seed is 0 to 4294967295",
                    "any seed finds a tour; the same seed and rounds find the same one",
                ),
                TourKey::Rounds => (
                    MOST_ROUNDS,
                    "the tour's rounds",
                    "rounds are 0 to 100000 (more take minutes)",
                    "3000 rounds (the default) find tours within a percent of PyVRP's best in a minute",
                ),
            };
            if !(0..=most).contains(&value.value) {
                let (span, value) = (value.span, self.written(value));
                self.error(span, K::Limit { what, value, limit, help });
                ok = false;
                continue;
            }
            match key {
                TourKey::Seed => tour.seed = value.value as u64,
                TourKey::Rounds => tour.rounds = value.value as u64,
            }
        }
        if let (Some(order), Some((_, first))) = (order, raw.tour.first())
            && order != Order::Fastest
        {
            self.error(first.span, K::TourUnused);
        }
        ok.then_some(tour)
    }
}
