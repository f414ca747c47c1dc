//! Run a parser on one fuzz case: a panic or a hang becomes a value the harness reports.
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc;
use std::time::Duration;

/// What one case did.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Accepted,
    /// Refused with this message (the whole error chain).
    Rejected(String),
    Panicked(String),
    /// Still running after the watchdog's limit.
    Hung,
}

/// A parse should take milliseconds; this is far above any legitimate one, so only a loop
/// that does not end trips it (it is not a performance bound).
pub const HANG_LIMIT: Duration = Duration::from_secs(60);

/// Run `f` on its own thread; wait at most `limit`.
pub fn run_guarded<F>(f: F, limit: Duration) -> Outcome
where
    F: FnOnce() -> Result<(), String> + Send + 'static,
{
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = catch_unwind(AssertUnwindSafe(f));
        let _ = tx.send(match r {
            Ok(Ok(())) => Outcome::Accepted,
            Ok(Err(m)) => Outcome::Rejected(m),
            Err(p) => Outcome::Panicked(
                p.downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "non-string panic".into()),
            ),
        });
    });
    rx.recv_timeout(limit).unwrap_or(Outcome::Hung)
}

/// Does `message` name `key`? Keys are matched as whole identifiers, so `x` is not found
/// inside `max_x`.
pub fn names_key(message: &str, key: &str) -> bool {
    let is_ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    message.match_indices(key).any(|(at, _)| {
        let before = message[..at].chars().next_back();
        let after = message[at + key.len()..].chars().next();
        !before.is_some_and(is_ident) && !after.is_some_and(is_ident)
    })
}

/// Does `message` name a config field: by its dotted path (`fine.sigma_pa`,
/// `particle[0].radius_m`, the table header `[packing.diameter]` of a TOML excerpt), or in
/// backquotes (``unknown field `x` ``)? A check across fields (an
/// initial overlap from a moved packing box, an inertial number from a changed pressure)
/// cannot name the edited key but names the bound it enforces. File names do not count.
pub fn names_a_field(message: &str) -> bool {
    // A key in backquotes (`unknown field `x``, `` `steady` is empty``).
    let quoted = message.split('`').skip(1).step_by(2).any(|w| {
        !w.is_empty()
            && w.starts_with(|c: char| c.is_ascii_lowercase() || c == '_')
            && w.chars()
                .all(|c| c.is_ascii_alphanumeric() || "_.[]".contains(c))
    });
    let is_ident = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '[' || c == ']';
    quoted
        || message
            .split(|c: char| !(is_ident(c) || c == '.'))
            .any(|w| {
                let w = w.trim_matches(|c| c == '.' || c == '[' || c == ']');
                let segs: Vec<&str> = w.split('.').collect();
                let last = segs.last().copied().unwrap_or("");
                segs.len() >= 2
                    && segs
                        .iter()
                        .all(|s| s.len() >= 2 && s.starts_with(|c: char| c.is_ascii_lowercase()))
                    && !["toml", "csv", "json", "bin", "png", "md", "rs"].contains(&last)
            })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outcomes_are_told_apart() {
        let l = Duration::from_secs(5);
        assert_eq!(run_guarded(|| Ok(()), l), Outcome::Accepted);
        assert_eq!(
            run_guarded(|| Err("bad `x`".into()), l),
            Outcome::Rejected("bad `x`".into())
        );
        assert!(matches!(
            run_guarded(|| panic!("boom"), l),
            Outcome::Panicked(m) if m == "boom"
        ));
        assert_eq!(
            run_guarded(
                || {
                    std::thread::sleep(Duration::from_secs(2));
                    Ok(())
                },
                Duration::from_millis(50)
            ),
            Outcome::Hung
        );
    }

    #[test]
    fn keys_match_as_whole_identifiers() {
        assert!(names_key("fine.sigma_pa must be > 0", "sigma_pa"));
        assert!(names_key("missing field `seed`", "seed"));
        assert!(!names_key("fine.max_sigma_pa must be > 0", "sigma_pa"));
        assert!(!names_key("seeds", "seed"));
    }

    #[test]
    fn field_paths_are_told_from_file_names_and_prose() {
        assert!(names_a_field(
            "above coarse.levers.max_inertial_number = 0.001"
        ));
        assert!(names_a_field(
            "invalid value for `particle[0].radius_m`: must be > 0"
        ));
        assert!(!names_a_field(
            "cannot parse pipeline.toml: e.g. a typo at 1.25"
        ));
        assert!(!names_a_field("content hash mismatch"));
        assert!(names_a_field(
            "47 | [packing.diameter]\ninvalid type: sequence, expected f64"
        ));
        assert!(names_a_field("unknown field `_`, expected `min` or `max`"));
        assert!(!names_a_field("no `` here, nor `1.5`"));
    }
}
