//! Did-you-mean for unknown keys and names, shared by field files and missions.

/// The closest of `options` to `word`, if it is close enough to be a typo (Jaro-Winkler
/// similarity of at least 0.8).
pub fn did_you_mean<'a>(word: &str, options: &[&'a str]) -> Option<&'a str> {
    options
        .iter()
        .map(|o| (strsim::jaro_winkler(word, o), *o))
        .filter(|(score, _)| *score >= 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, o)| o)
}
