//! The stress suite of issue 9. [`mutate`] and [`csv_edit`] edit valid documents into bad ones for the
//! parser fuzzers (`tests/parsers/fuzz.rs`); [`guard`] runs one parse under a watchdog so a
//! panic or a hang is a reported failure, not a crashed or stuck test; [`matrix`] is the
//! numerical-stability matrix (`stress-matrix`).
pub mod csv_edit;
pub mod guard;
pub mod matrix;
pub mod mutate;
