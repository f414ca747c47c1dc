//! The small mould of the compactor's tests: a 40 mm mould holding ~140 spheres of 2.36-4.75
//! mm (data/small_mould_mix.toml), under Table 2's closure.
use std::path::{Path, PathBuf};

/// Table 2's closure file of the repository.
pub fn paper_closure() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reference/paper-table2.toml")
}

/// A config of the small mould: `[coarse]` with the keys `coarse` adds, the mix, then `rest`
/// (presets, binders, a study).
pub fn small_mould_config(coarse: &str, rest: &str) -> String {
    format!(
        r#"
[coarse]
closure_file = "{}"
mould_diameter_m = 0.04
specimen_mass_kg = 0.02
# Settled at 10x the default threshold: the physical-time filling creeps for long.
settle_energy_fraction = 1.0e-3
{coarse}
{mix}
{rest}
"#,
        paper_closure().display(),
        mix = include_str!("../data/small_mould_mix.toml")
    )
}
