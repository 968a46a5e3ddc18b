//! Quantities for a person: durations and distances as every layer that shows them writes
//! them (the program's text, the run's recap and progress lines, the terminal UI).

/// `1 h 02 min`, `14 min 05 s`, `42 s`.
pub fn duration(seconds: f64) -> String {
    let s = seconds.round() as u64;
    match (s / 3600, (s % 3600) / 60, s % 60) {
        (0, 0, sec) => format!("{sec} s"),
        (0, min, sec) => format!("{min} min {sec:02} s"),
        (h, min, _) => format!("{h} h {min:02} min"),
    }
}

/// `1,834 m`.
pub fn metres(m: f64) -> String {
    let whole = m.round() as u64;
    let digits = whole.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    format!("{out} m")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_and_metres_read_well() {
        assert_eq!(duration(42.4), "42 s");
        assert_eq!(duration(845.0), "14 min 05 s");
        assert_eq!(duration(3720.0), "1 h 02 min");
        assert_eq!(metres(1834.4), "1,834 m");
        assert_eq!(metres(999.0), "999 m");
        assert_eq!(metres(1234567.0), "1,234,567 m");
    }
}
