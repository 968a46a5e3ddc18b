//! Journals of an older furrow replayed by this one: a phase line from before the fields a
//! newer furrow adds matches the replayed line without them.

/// What a phase line holds that an older furrow's did not: a replay of a journal of before
/// these matches its lines without them.
const NEWER_PHASE_KEYS: [&str; 3] = ["planned_s", "pieces", "interrupted"];

/// Whether the journal's line `expected` is the replayed line `replayed`: the same text, or
/// a phase line of an older furrow (without what newer ones add, [`NEWER_PHASE_KEYS`]) that
/// says all the replayed one says of the rest.
pub(super) fn same_line(expected: &str, replayed: &str) -> bool {
    if expected == replayed {
        return true;
    }
    if !expected.starts_with("{\"kind\":\"phase\"") {
        return false;
    }
    let (Ok(serde_json::Value::Object(old)), Ok(serde_json::Value::Object(mut new))) = (
        serde_json::from_str::<serde_json::Value>(expected),
        serde_json::from_str::<serde_json::Value>(replayed),
    ) else {
        return false;
    };
    if NEWER_PHASE_KEYS.iter().any(|k| old.contains_key(*k)) {
        return false;
    }
    for key in NEWER_PHASE_KEYS {
        new.remove(key);
    }
    old == new
}
