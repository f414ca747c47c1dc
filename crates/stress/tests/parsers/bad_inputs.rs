//! The checked list of hand-written bad inputs (issue 9): each edit of a valid document and
//! the exact error it gives, through the same loading a binary does before it simulates.
//! The list is the documentation of those errors (README, "Bad input"): a change of any
//! message fails here and is updated on purpose.
use crate::read;

/// `text` with the value at the dotted `path` (`a.b.0.c`: index 0 of array `b`) replaced.
fn set(text: &str, path: &str, value: toml::Value) -> String {
    let mut doc: toml::Value = toml::from_str(text).unwrap();
    let mut v = &mut doc;
    let segs: Vec<&str> = path.split('.').collect();
    for (k, s) in segs.iter().enumerate() {
        let last = k + 1 == segs.len();
        v = match (s.parse::<usize>(), v) {
            (Ok(i), toml::Value::Array(a)) => &mut a[i],
            (_, toml::Value::Table(t)) if last => {
                t.insert(s.to_string(), value);
                return toml::to_string(&doc).unwrap();
            }
            (_, toml::Value::Table(t)) => t.get_mut(*s).unwrap_or_else(|| panic!("no {path}")),
            _ => panic!("bad path {path}"),
        };
    }
    *v = value;
    toml::to_string(&doc).unwrap()
}

fn f(v: f64) -> toml::Value {
    toml::Value::Float(v)
}
fn floats(v: &[f64]) -> toml::Value {
    toml::Value::Array(v.iter().map(|x| f(*x)).collect())
}
fn half(text: &str) -> String {
    text[..text.len() / 2].to_string()
}

fn fine(text: &str) -> String {
    fine_with_preset(text, None)
}
fn fine_with_preset(text: &str, preset: Option<&str>) -> String {
    match shear_cell::config::load(text, preset).and_then(|c| c.resolve()) {
        Ok(_) => "accepted".into(),
        Err(e) => format!("{e:#}"),
    }
}
fn coarse(text: &str) -> String {
    let r = compactor::config::load(text, None).and_then(|(c, binders)| {
        let mix = c.mix.summary()?;
        c.regime(&mix, &gsr::GsrParams::paper_table2(), &binders)
    });
    match r {
        Ok(_) => "accepted".into(),
        Err(e) => format!("{e:#}"),
    }
}
fn closure(text: &str) -> String {
    match gsr::ClosureFile::from_toml(text, "closure.toml") {
        Ok(_) => "accepted".into(),
        Err(e) => e.to_string(),
    }
}
/// The paper's closure with a coating of this solid fraction (the compactor builds one per
/// binder from the mix design).
fn coating(solid_fraction: f64) -> String {
    let c = gsr::Coating::physical(0.24, 0.6e-3, 2650.0, solid_fraction);
    match gsr::Closure::new(gsr::GsrParams::paper_table2(), c) {
        Ok(_) => "accepted".into(),
        Err(e) => e.to_string(),
    }
}
fn scene(text: &str) -> String {
    match dem::io::scene::Scene::from_toml(text, "scene.toml").and_then(|s| s.build()) {
        Ok(_) => "accepted".into(),
        Err(e) => e.to_string(),
    }
}
fn sweep(text: &str) -> String {
    match crate::read_sweep_text(text) {
        Ok(()) => "accepted".into(),
        Err(e) => e,
    }
}

/// Replace field `col` of data row `row` (1-based) of a CSV.
fn csv_cell(text: &str, row: usize, col: &str, value: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let c = lines[0].split(',').position(|h| h == col).unwrap();
    let mut cells: Vec<&str> = lines[row].split(',').collect();
    cells[c] = value;
    lines[row] = cells.join(",");
    lines.join("\n") + "\n"
}

#[test]
fn every_bad_input_gives_its_documented_error() {
    let pipeline = read("pipeline.toml");
    let paper = read("reference/paper-table2.toml");
    let two = read("examples/two_spheres.toml");
    let csv = read("crates/stress/tests/data/quick_sweep.csv");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "fine: zero particle count",
            fine(&set(&pipeline, "fine.particle_count", toml::Value::Integer(0))),
            "fine.particle_count must be in [50, 50000], got 0",
        ),
        (
            "fine: negative diameter",
            fine(&set(&pipeline, "fine.diameter_mean_m", f(-1.25e-3))),
            "fine.diameter_mean_m must be in [1e-6, 1] m, got -0.00125",
        ),
        (
            // Found by the fuzzer (seed 2, case 17,412): an infinite cell reached the wall
            // builder and indexed out of bounds. Any value above the bound takes the same path.
            "fine: huge diameter",
            fine(&set(&pipeline, "fine.diameter_mean_m", f(1e3))),
            "fine.diameter_mean_m must be in [1e-6, 1] m, got 1000",
        ),
        (
            "fine: zero density",
            fine(&set(&pipeline, "fine.density_kg_m3", f(0.0))),
            "fine.density_kg_m3 must be finite and > 0, got 0",
        ),
        (
            "fine: negative pressure",
            fine(&set(&pipeline, "fine.target_sigma_pa", f(-100.0))),
            "fine.target_sigma_pa must be finite and > 0, got -100",
        ),
        (
            // Found by the fuzzer (seed 2, case 2,929): the message named no key.
            "fine: a preset that is not a table",
            fine_with_preset(
                &set(&pipeline, "fine.preset.quick", f(f64::NAN)),
                Some("quick"),
            ),
            "fine.preset.quick must be a table ([fine.preset.quick]), got a float",
        ),
        (
            "fine: restitution 0",
            fine(&set(&pipeline, "fine.restitution", f(0.0))),
            "fine.restitution must be in (0, 1], got 0",
        ),
        (
            "fine: restitution above 1",
            fine(&set(&pipeline, "fine.restitution", f(1.5))),
            "fine.restitution must be in (0, 1], got 1.5",
        ),
        (
            "fine: unknown key",
            fine(&set(&pipeline, "fine.sigma_typo_pa", f(1.0))),
            r#"[fine]: unknown field `sigma_typo_pa`, expected one of `name`, `seed`, `particle_count`, `diameter_mean_m`, `diameter_half_range_m`, `gap_diameters`, `restitution`, `friction`, `density_kg_m3`, `youngs_modulus_pa`, `poisson_ratio`, `reduce_stiffness`, `stiffness_floor`, `max_overlap_fraction`, `target_sigma_pa`, `transient_strain`, `max_transient_strain`, `rate_control_adaptive`, `measure_strain`, `blocks`, `samples_per_strain`, `dt_safety`, `point`, `target`
"#,
        ),
        (
            "fine: empty sweep",
            fine(&set(&pipeline, "fine.target", toml::Value::Array(vec![]))),
            "the sweep is empty: give [[fine.point]] or [[fine.target]] entries",
        ),
        ("fine: truncated file", fine(&half(&pipeline)), r#"pipeline config is not valid TOML: TOML parse error at line 172, column 11
    |
172 | target = [
    |           ^
unclosed array, expected `]`
"#),
        (
            "coarse: zero pressure",
            coarse(&set(&pipeline, "coarse.pressure_pa", f(0.0))),
            "coarse.pressure_pa must be > 0, got 0",
        ),
        (
            "coarse: negative mould diameter",
            coarse(&set(&pipeline, "coarse.mould_diameter_m", f(-0.15))),
            "coarse.mould_diameter_m must be > 0, got -0.15",
        ),
        (
            "coarse: zero aggregate density",
            coarse(&set(&pipeline, "coarse.mix.aggregate_density_kg_m3", f(0.0))),
            "coarse.mix.aggregate_density_kg_m3 must be > 0, got 0",
        ),
        (
            "coarse: empty gradation",
            coarse(&set(
                &set(&pipeline, "coarse.mix.sieves_m", floats(&[])),
                "coarse.mix.passing_percent",
                floats(&[]),
            )),
            "coarse.mix.sieves_m and passing_percent need the same length >= 2, got 0 and 0",
        ),
        (
            "coarse: percent passing not monotone",
            coarse(&set(
                &pipeline,
                "coarse.mix.passing_percent",
                floats(&[100.0, 97.0, 99.0, 65.0, 48.0, 35.0, 24.0, 13.0, 7.0, 4.5]),
            )),
            "coarse.mix.passing_percent[2] = 99 must be in [0, 100] and not above the entry before it",
        ),
        (
            "coarse: zero binder viscosity",
            coarse(&set(&pipeline, "binder.0.eta_fl_pa_s", f(0.0))),
            "binder[0].eta_fl_pa_s must be > 0 (Pa s; 240 cP = 0.24), got 0",
        ),
        (
            "closure: coating solid fraction at phi_m",
            coating(0.62),
            "invalid value for `coating.solid_fraction`: must be in (0, phi_m = 0.62), got 0.62",
        ),
        (
            "closure: wrong schema version",
            closure(&set(&paper, "schema_version", toml::Value::Integer(2))),
            "invalid value for `schema_version`: this build reads version 1, got 2",
        ),
        (
            "closure: a value changed, hash not updated",
            closure(&paper.replace("mu_1 = 0.27", "mu_1 = 0.28")),
            "closure file closure.toml: `content_sha256` does not match the content (recorded da998740f17d8926cb064b126e59bb4624e3a47023e73a04bef654422681c92b, computed ec5788b943f9e7cac8d9740c7222ed6d38d9b084bfbf70c4c9567651018deb69): the file was edited after it was written",
        ),
        ("closure: truncated file", closure(&half(&paper)), r#"cannot parse closure file closure.toml: TOML parse error at line 18, column 179
   |
18 | basis = "implied by the input ranges of the paper's Table 2 (eta_fl 1e-4..1e4 cP, sigma 100..500 Pa, gamma_dot 0.16..46 1/s, d = 1.25 mm, rho = 2650 kg/m^3); the paper publishes 
   |                                                                                                                                                                                   ^
invalid basic string, expected `"`
"#),
        (
            "scene: wrong schema version",
            scene(&set(&two, "schema_version", toml::Value::Integer(2))),
            "invalid value for `schema_version`: this build reads schema 1, got 2",
        ),
        (
            "scene: negative radius",
            scene(&set(&two, "particle.0.radius_m", f(-1e-3))),
            "invalid value for `particle[0].radius_m`: must be > 0, got -0.001",
        ),
        (
            "scene: restitution above 1",
            scene(&set(&two, "material.0.restitution", f(1.5))),
            "invalid value for `material[0].restitution`: must be in (0, 1], got 1.5",
        ),
        ("scene: truncated file", scene(&half(&two)), r#"cannot parse scene.toml: TOML parse error at line 14, column 19
   |
14 | lo_m = [-0.01, -0.
   |                   ^
unclosed array, expected `]`
"#),
        (
            "sweep csv: NaN mu_eff",
            sweep(&csv_cell(&csv, 1, "mu_eff", "NaN")),
            "sweep file sweep.csv: row 1: `mu_eff` = NaN is not finite",
        ),
        (
            "sweep csv: NaN sigma",
            sweep(&csv_cell(&csv, 2, "sigma_measured_pa", "NaN")),
            "sweep file sweep.csv: row 2: `sigma_measured_pa` = NaN is not finite",
        ),
        (
            "sweep csv: phi above 1",
            sweep(&csv_cell(&csv, 1, "phi", "1.2")),
            "sweep file sweep.csv: row 1 (`q_r1_km4`): `phi` = 1.2 must be in (0, 1)",
        ),
        (
            "sweep csv: missing column",
            sweep(&csv.replace("mu_eff_stderr", "mu_eff_err")),
            "sweep file sweep.csv: missing columns: mu_eff_stderr",
        ),
        ("sweep csv: truncated file", sweep(&half(&csv)), "sweep file sweep.csv: row 5: `steady` is empty"),
    ];
    let wrong: Vec<String> = cases
        .iter()
        .filter(|(_, got, want)| got != want)
        .map(|(name, got, want)| format!("{name}\n  want: {want}\n  got:  {got}"))
        .collect();
    assert!(wrong.is_empty(), "\n{}", wrong.join("\n"));
    // None of them is accepted.
    assert!(cases.iter().all(|(_, got, _)| got != "accepted"));
}
