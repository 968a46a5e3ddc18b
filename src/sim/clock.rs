//! The clocks of a run's records: a simulated run's (its start plus the simulated time) or a
//! real robot's (the computer's, UTC), and the one way times are written.

use serde::{Deserialize, Serialize};
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;

/// Which clock a record's times are read from, as the records name it (`simulated`, `utc`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ClockKind {
    Simulated,
    Utc,
}

impl ClockKind {
    /// The name the records write.
    pub fn name(self) -> &'static str {
        match self {
            ClockKind::Simulated => "simulated",
            ClockKind::Utc => "utc",
        }
    }
}

/// The clock a log's times are read from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Clock {
    /// A simulated run: its start (UTC) plus the simulated time.
    Simulated { started: OffsetDateTime },
    /// A real robot: the time now.
    Utc,
}

impl Clock {
    /// The simulated clock of a run that started at `started_utc` (RFC 3339; a journal from
    /// before sample logs has none, and its run's times are counted from the Unix epoch).
    pub fn simulated(started_utc: Option<&str>) -> Clock {
        let started = started_utc
            .and_then(|s| OffsetDateTime::parse(s, &Rfc3339).ok())
            .unwrap_or(OffsetDateTime::UNIX_EPOCH);
        Clock::Simulated { started }
    }

    /// Which clock this is.
    pub fn kind(&self) -> ClockKind {
        match self {
            Clock::Simulated { .. } => ClockKind::Simulated,
            Clock::Utc => ClockKind::Utc,
        }
    }
}

/// A time as every row of the log writes it: RFC 3339 in UTC to the millisecond, always
/// three digits (`2026-06-01T12:00:41.300Z`), whichever clock it came from; RFC 3339's own
/// formatting drops or adds digits with the value, so a column's times would not line up.
pub fn utc_millis(at: OffsetDateTime) -> String {
    let at = at.to_offset(time::UtcOffset::UTC);
    format!(
        "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:03}Z",
        at.year(),
        u8::from(at.month()),
        at.day(),
        at.hour(),
        at.minute(),
        at.second(),
        at.millisecond()
    )
}

/// The start of a run now, as a journal's header keeps it (whole seconds, UTC).
pub fn now_utc() -> String {
    let now = OffsetDateTime::now_utc();
    let now = now.replace_nanosecond(0).unwrap_or(now);
    now.format(&Rfc3339).unwrap_or_default()
}
