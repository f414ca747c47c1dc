//! `compactor study`: a paired study on common fillings (issue 39). A config's `[study]`
//! table names seeds, arms (a preset and a binder each) and contrasts (an arm against a
//! reference arm). Every arm runs once per seed, all arms of a seed compacting the one
//! filling that seed gives (shared through `OUT/fillings`, keyed by what the filling depends
//! on); a contrast is then read seed by seed, as paired differences, so the filling-to-filling
//! scatter cancels and what is left is the scatter of the gyrations themselves.
//!
//! For each contrast and measure (phi_coarse at the study's gyrations, and the compaction
//! slope per decade of N): the mean paired difference, its standard error SD / sqrt(n), the
//! 95 % interval with Student's t at n - 1 degrees of freedom, whether zero is outside it
//! (resolved), and the smallest resolvable difference t_975 SE: the mean difference a study
//! of this size and scatter needs to resolve at 95 %.
//!
//! Runs go `jobs` at a time, each on one thread (its results do not depend on the thread
//! count); a killed study resumes: finished runs are skipped and a run in progress resumes
//! from its checkpoint. The first arm runs for every seed first, so each filling is made
//! once before the other arms read it.
use crate::outputs::run_all;
use crate::record::{parse_rows, RunOptions};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use stage::stats::t975;
use stage::{atomic_write, sha256_bytes};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// `[study]` of a config.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// Filling seeds (`coarse.seed` of each run).
    pub seeds: Vec<u64>,
    /// Gyrations at which phi_coarse is compared (each at most `coarse.gyrations`).
    #[serde(default = "default_at")]
    pub phi_at_gyrations: Vec<u32>,
    pub arm: Vec<Arm>,
    pub contrast: Vec<Contrast>,
}

fn default_at() -> Vec<u32> {
    vec![8, 30, 100]
}

/// One arm: the config with `preset` (none: `[coarse]` as it is) for `binder`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arm {
    pub name: String,
    #[serde(default)]
    pub preset: Option<String>,
    pub binder: String,
    /// What the arm changes, for the report.
    #[serde(default)]
    pub note: String,
}

/// `arm` minus `reference`, seed by seed.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Contrast {
    pub name: String,
    pub arm: String,
    pub reference: String,
}

#[derive(Deserialize)]
struct File {
    study: Option<StudySpec>,
    #[serde(flatten)]
    _rest: toml::Table,
}

/// The `[study]` of `config`, checked against the config's presets and binders.
pub fn load(config: &Path) -> Result<StudySpec> {
    let text =
        std::fs::read_to_string(config).with_context(|| format!("reading {}", config.display()))?;
    let file: File =
        toml::from_str(&text).with_context(|| format!("parsing {}", config.display()))?;
    let Some(s) = file.study else {
        bail!("{} has no [study] section", config.display());
    };
    if s.seeds.is_empty() {
        bail!("study.seeds must name at least one seed");
    }
    if s.arm.is_empty() {
        bail!("study.arm must name at least one arm");
    }
    let mut names = std::collections::BTreeSet::new();
    for (k, a) in s.arm.iter().enumerate() {
        if !names.insert(a.name.as_str()) {
            bail!("study.arm[{k}].name {:?} appears twice", a.name);
        }
        let ok = !a.name.is_empty()
            && a.name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c));
        if !ok {
            bail!("study.arm[{k}].name must be letters, digits, '.', '_', '-' (it names a folder), got {:?}", a.name);
        }
        let (cfg, binders) = crate::config::load(&text, a.preset.as_deref())
            .with_context(|| format!("study.arm[{k}] ({})", a.name))?;
        if !binders.iter().any(|b| b.name == a.binder) {
            bail!(
                "study.arm[{k}].binder {:?} names no [[binder]] of the config",
                a.binder
            );
        }
        if let Some(&n) = s
            .phi_at_gyrations
            .iter()
            .find(|&&n| n > cfg.gyrations || n == 0)
        {
            bail!(
                "study.phi_at_gyrations has {n}: it must be in [1, coarse.gyrations = {}] for arm {}",
                cfg.gyrations,
                a.name
            );
        }
    }
    for (k, c) in s.contrast.iter().enumerate() {
        for (field, arm) in [("arm", &c.arm), ("reference", &c.reference)] {
            if !names.contains(arm.as_str()) {
                bail!(
                    "study.contrast[{k}].{field} = {arm:?} names no study.arm; allowed: {}",
                    names
                        .iter()
                        .map(|n| format!("{n:?}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
    }
    Ok(s)
}

/// `OUT/study.provenance.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyProvenance {
    #[serde(flatten)]
    pub origin: stage::provenance::Origin,
    pub engine_version: String,
    pub model_version: u32,
    pub config_file: String,
    pub config_sha256: String,
    pub study: StudySpec,
    pub runs_finished: usize,
    pub runs_planned: usize,
    pub curves_sha256: crate::provenance::Hashes,
    pub runs_csv_sha256: String,
    pub contrasts_csv_sha256: String,
    pub method: String,
}

/// The folder of one run.
fn run_dir(out: &Path, arm: &str, seed: u64) -> PathBuf {
    out.join(arm).join(format!("seed_{seed}"))
}

/// Run every arm for every seed (`jobs` at once), then [`analyse`].
pub fn run(config: &Path, out: &Path, jobs: usize) -> Result<()> {
    let s = load(config)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    // The first arm of every seed first: it makes the seed's filling.
    let mut order: Vec<(usize, u64)> = s.seeds.iter().map(|&seed| (0, seed)).collect();
    for a in 1..s.arm.len() {
        order.extend(s.seeds.iter().map(|&seed| (a, seed)));
    }
    let total = order.len();
    let queue = Mutex::new(order.into_iter().enumerate());
    let failures = Mutex::new(Vec::<String>::new());
    let start = Instant::now();
    // A bar over the runs on a terminal; the start and end of each run as lines.
    let reporter = stage::progress::Reporter::new(false);
    let finished = Mutex::new(reporter.bar("study: run", total as u64).without_log_lines());
    let worker = || -> Result<()> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
        loop {
            let Some((k, (a, seed))) = queue.lock().expect("queue").next() else {
                return Ok(());
            };
            let arm = &s.arm[a];
            let dir = run_dir(out, &arm.name, seed);
            let opts = RunOptions {
                preset: arm.preset.clone(),
                binder: Some(arm.binder.clone()),
                out: dir.clone(),
                quiet: true,
                seed: Some(seed),
                filling_dir: Some(out.join("fillings")),
                ..Default::default()
            };
            let t0 = Instant::now();
            reporter.note(format!(
                "study: run {}/{total} started: arm {} seed {seed} ({})",
                k + 1,
                arm.name,
                dir.display()
            ));
            match pool.install(|| run_all(config, &opts)) {
                Ok(_) => reporter.note(format!(
                    "study: run {}/{total} done: arm {} seed {seed} in {:.0} s (study {:.0} s so far)",
                    k + 1,
                    arm.name,
                    t0.elapsed().as_secs_f64(),
                    start.elapsed().as_secs_f64()
                )),
                Err(e) => {
                    let msg = format!("arm {} seed {seed}: {e:#}", arm.name);
                    reporter.note(format!("study: run {}/{total} FAILED: {msg}", k + 1));
                    failures.lock().expect("failures").push(msg);
                }
            }
            finished.lock().expect("finished").inc(String::new);
        }
    };
    std::thread::scope(|scope| -> Result<()> {
        let handles: Vec<_> = (0..jobs.max(1)).map(|_| scope.spawn(worker)).collect();
        for h in handles {
            h.join()
                .map_err(|_| anyhow::anyhow!("a study worker panicked"))??;
        }
        Ok(())
    })?;
    finished.into_inner().expect("finished").finish();
    let failed = failures.into_inner().expect("failures");
    if !failed.is_empty() {
        bail!(
            "{} of {total} runs failed: {}",
            failed.len(),
            failed.join("; ")
        );
    }
    analyse(config, out)
}

/// What one run gives the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    pub arm: String,
    pub seed: u64,
    pub binder: String,
    /// phi_coarse at `phi_at_gyrations`, in that order.
    pub phi_at: Vec<f64>,
    /// Least-squares slope of phi_coarse against log10 N over every gyration.
    pub slope_per_decade: f64,
    pub final_height_m: f64,
    /// Medians over the gyrations of the per-gyration regime probes.
    pub lubrication_to_contact: f64,
    pub binder_share: f64,
    pub coating_stokes_number: f64,
    pub inertial_number: f64,
}

/// One measure of one contrast over the seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContrastRow {
    pub contrast: String,
    pub measure: String,
    pub pairs: usize,
    pub mean_difference: f64,
    pub sd: f64,
    pub stderr: f64,
    pub t_975: f64,
    pub ci_low: f64,
    pub ci_high: f64,
    pub resolved: bool,
    /// t_975 x stderr: the smallest mean difference this study resolves at 95 %.
    pub smallest_resolvable: f64,
    /// The reference arm's mean of the measure (to read the difference against).
    pub reference_mean: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// Read one run's curve; None if it has not finished.
fn summarise_run(out: &Path, s: &StudySpec, arm: &Arm, seed: u64) -> Result<Option<RunSummary>> {
    let path = run_dir(out, &arm.name, seed).join(format!("{}.csv", arm.binder));
    let Ok(bytes) = std::fs::read(&path) else {
        return Ok(None);
    };
    let rows = parse_rows(&bytes, &path)?;
    let phi_at = s
        .phi_at_gyrations
        .iter()
        .map(|&n| {
            rows.iter()
                .find(|r| r.gyration == n)
                .map(|r| r.phi_coarse)
                .with_context(|| format!("{}: no gyration {n}", path.display()))
        })
        .collect::<Result<Vec<_>>>()?;
    let n: Vec<f64> = rows.iter().map(|r| r.gyration as f64).collect();
    let phi: Vec<f64> = rows.iter().map(|r| r.phi_coarse).collect();
    let slope = crate::curve::slope(&n, &phi).map_or(f64::NAN, |s| s.0);
    let med = |f: &dyn Fn(&crate::record::GyrationRow) -> Option<f64>| {
        median(rows.iter().filter_map(f).collect())
    };
    Ok(Some(RunSummary {
        arm: arm.name.clone(),
        seed,
        binder: arm.binder.clone(),
        phi_at,
        slope_per_decade: slope,
        final_height_m: rows.last().map_or(f64::NAN, |r| r.height_m),
        lubrication_to_contact: med(&|r| r.lubrication_to_contact_force),
        binder_share: med(&|r| r.binder_share_median),
        coating_stokes_number: med(&|r| r.coating_stokes_number_median),
        inertial_number: med(&|r| Some(r.inertial_number)),
    }))
}

/// The paired statistics of `d` (one difference per seed).
pub fn paired(
    contrast: &str,
    measure: &str,
    d: &[f64],
    reference_mean: f64,
) -> Option<ContrastRow> {
    let n = d.len();
    if n < 2 {
        return None;
    }
    let mean = d.iter().sum::<f64>() / n as f64;
    let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let se = sd / (n as f64).sqrt();
    let t = t975(n - 1);
    Some(ContrastRow {
        contrast: contrast.into(),
        measure: measure.into(),
        pairs: n,
        mean_difference: mean,
        sd,
        stderr: se,
        t_975: t,
        ci_low: mean - t * se,
        ci_high: mean + t * se,
        resolved: mean.abs() > t * se,
        smallest_resolvable: t * se,
        reference_mean,
    })
}

/// `OUT/runs.csv`, `OUT/contrasts.csv`, `OUT/curves.png` and `OUT/study.provenance.json` from
/// the finished runs (nothing is simulated).
pub fn analyse(config: &Path, out: &Path) -> Result<()> {
    let s = load(config)?;
    let mut runs = Vec::new();
    let mut curve_hashes = crate::provenance::Hashes::new();
    for arm in &s.arm {
        for &seed in &s.seeds {
            if let Some(r) = summarise_run(out, &s, arm, seed)? {
                let path = run_dir(out, &arm.name, seed).join(format!("{}.csv", arm.binder));
                curve_hashes.insert(
                    format!("{}/seed_{seed}", arm.name),
                    stage::sha256_file(&path)?,
                );
                runs.push(r);
            }
        }
    }
    let measures: Vec<String> = s
        .phi_at_gyrations
        .iter()
        .map(|n| format!("phi_coarse_at_{n}"))
        .chain(std::iter::once("slope_per_decade".to_string()))
        .collect();
    let value = |r: &RunSummary, m: usize| {
        if m < r.phi_at.len() {
            r.phi_at[m]
        } else {
            r.slope_per_decade
        }
    };
    let find = |arm: &str, seed: u64| runs.iter().find(|r| r.arm == arm && r.seed == seed);
    let mut rows = Vec::new();
    for c in &s.contrast {
        for (m, measure) in measures.iter().enumerate() {
            let (mut d, mut refs) = (Vec::new(), Vec::new());
            for &seed in &s.seeds {
                if let (Some(a), Some(r)) = (find(&c.arm, seed), find(&c.reference, seed)) {
                    d.push(value(a, m) - value(r, m));
                    refs.push(value(r, m));
                }
            }
            let ref_mean = refs.iter().sum::<f64>() / refs.len().max(1) as f64;
            if let Some(row) = paired(&c.name, measure, &d, ref_mean) {
                rows.push(row);
            }
        }
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["arm".to_string(), "seed".into(), "binder".into()];
    header.extend(measures.iter().cloned());
    header.extend(
        [
            "final_height_m",
            "lubrication_to_contact_force_median",
            "binder_share_median",
            "coating_stokes_number_median",
            "inertial_number_median",
        ]
        .map(String::from),
    );
    w.write_record(&header)?;
    for r in &runs {
        let mut rec = vec![r.arm.clone(), r.seed.to_string(), r.binder.clone()];
        rec.extend((0..measures.len()).map(|m| value(r, m).to_string()));
        rec.extend(
            [
                r.final_height_m,
                r.lubrication_to_contact,
                r.binder_share,
                r.coating_stokes_number,
                r.inertial_number,
            ]
            .map(|v| v.to_string()),
        );
        w.write_record(&rec)?;
    }
    let runs_csv = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &rows {
        w.serialize(r)?;
    }
    let contrasts_csv = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
    atomic_write(&out.join("runs.csv"), &runs_csv)?;
    atomic_write(&out.join("contrasts.csv"), &contrasts_csv)?;
    write_curves_figure(out, &s, &curve_hashes)?;
    let text = std::fs::read(config)?;
    let prov = StudyProvenance {
        origin: stage::provenance::Origin::now(crate::CODE_VERSION),
        engine_version: dem::CODE_VERSION.to_string(),
        model_version: crate::MODEL_VERSION,
        config_file: config.display().to_string(),
        config_sha256: sha256_bytes(&text),
        runs_finished: runs.len(),
        runs_planned: s.arm.len() * s.seeds.len(),
        study: s.clone(),
        curves_sha256: curve_hashes,
        runs_csv_sha256: sha256_bytes(&runs_csv),
        contrasts_csv_sha256: sha256_bytes(&contrasts_csv),
        method: "paired differences arm - reference over the seeds (common fillings); stderr = SD / sqrt(n); 95 % interval with Student's t at n - 1 dof; resolved: |mean| > t_975 stderr; smallest_resolvable = t_975 stderr; slope: least squares of phi_coarse on log10 N over every gyration".to_string(),
    };
    stage::provenance::write(&out.join("study.provenance.json"), &prov)?;
    println!(
        "study {}: {} of {} runs finished; {} contrast rows in {}",
        config.display(),
        runs.len(),
        s.arm.len() * s.seeds.len(),
        rows.len(),
        out.join("contrasts.csv").display()
    );
    for r in &rows {
        println!(
            "  {:<32} {:<18} {:+.5} +- {:.5} (n {}, smallest resolvable {:.5}){}",
            r.contrast,
            r.measure,
            r.mean_difference,
            r.stderr,
            r.pairs,
            r.smallest_resolvable,
            if r.resolved { " resolved" } else { "" }
        );
    }
    Ok(())
}

/// An arm's label and its mean curve: (N, mean phi_coarse, standard error) per gyration.
type ArmCurve = (String, Vec<(f64, f64, f64)>);

/// `OUT/curves.png`: each arm's mean phi_coarse over the seeds against N (log), with the
/// band of +- one standard error of the mean.
fn write_curves_figure(
    out: &Path,
    s: &StudySpec,
    hashes: &crate::provenance::Hashes,
) -> Result<()> {
    use figures::PALETTE;
    use plotters::prelude::*;
    let mut arms: Vec<ArmCurve> = Vec::new();
    for arm in &s.arm {
        let curves: Vec<Vec<crate::record::GyrationRow>> = s
            .seeds
            .iter()
            .filter_map(|&seed| {
                let p = run_dir(out, &arm.name, seed).join(format!("{}.csv", arm.binder));
                std::fs::read(&p).ok().and_then(|b| parse_rows(&b, &p).ok())
            })
            .collect();
        if curves.is_empty() {
            continue;
        }
        let len = curves.iter().map(|c| c.len()).min().unwrap_or(0);
        let n = curves.len() as f64;
        let pts = (0..len)
            .map(|g| {
                let v: Vec<f64> = curves.iter().map(|c| c[g].phi_coarse).collect();
                let mean = v.iter().sum::<f64>() / n;
                let sd = if n > 1.0 {
                    (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
                } else {
                    0.0
                };
                (curves[0][g].gyration as f64, mean, sd / n.sqrt())
            })
            .collect();
        arms.push((format!("{} ({} seeds)", arm.name, curves.len()), pts));
    }
    if arms.is_empty() {
        return Ok(());
    }
    let (mut n_max, mut lo, mut hi) = (1.0f64, f64::MAX, f64::MIN);
    for (g, m, se) in arms.iter().flat_map(|a| a.1.iter().copied()) {
        n_max = n_max.max(g);
        lo = lo.min(m - se);
        hi = hi.max(m + se);
    }
    let pad = 0.05 * (hi - lo).max(0.005);
    // The JSON of the map (sorted keys, as every input hash here).
    let inputs = sha256_bytes(serde_json::to_string(hashes)?.as_bytes());
    let footer = format!("{} · curves {}", crate::CODE_VERSION, &inputs[..12]);
    let png = out.join("curves.png");
    let hi = figures::top_clear_of_legend(lo - pad, hi + pad, arms.len());
    figures::write_png(&png, &footer, |area| {
        let e = |e: plotters::drawing::DrawingAreaErrorKind<_>| e.to_string();
        let mut chart = ChartBuilder::on(area)
            .caption(
                "Mean compaction curve per arm (band: +- 1 s.e.)",
                ("sans-serif", 22),
            )
            .margin(figures::MARGIN_PX)
            .x_label_area_size(figures::X_LABEL_PX)
            .y_label_area_size(figures::Y_LABEL_PX)
            .build_cartesian_2d((1.0..n_max * 1.1).log_scale(), (lo - pad)..hi)
            .map_err(e)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.3}"))
            .x_desc("gyrations N")
            .y_desc("coarse solid fraction phi_coarse")
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .draw()
            .map_err(e)?;
        for (k, (name, pts)) in arms.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            let band: Vec<(f64, f64)> = pts
                .iter()
                .map(|p| (p.0, p.1 + p.2))
                .chain(pts.iter().rev().map(|p| (p.0, p.1 - p.2)))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(band, c.mix(0.2).filled())))
                .map_err(e)?;
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.0, p.1)),
                    c.stroke_width(2),
                ))
                .map_err(e)?
                .label(name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        figures::draw_legend(&mut chart)
    })
    .map_err(|m| anyhow::anyhow!("writing {}: {m}", png.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Differences 1, 2, 3 (n 3): mean 2, SD 1, SE 1/sqrt(3), t_975(2) = 4.3027, so the
    /// smallest resolvable mean is 2.484 and 2 is not resolved; 1.9, 2.0, 2.1 (SD 0.1) is.
    #[test]
    fn paired_statistics_by_hand() {
        let r = paired("c", "m", &[1.0, 2.0, 3.0], 10.0).unwrap();
        assert_eq!((r.pairs, r.mean_difference, r.sd), (3, 2.0, 1.0));
        assert!((r.stderr - 1.0 / 3f64.sqrt()).abs() < 1e-15);
        assert!((r.smallest_resolvable - 4.3027 / 3f64.sqrt()).abs() < 1e-4);
        assert!(!r.resolved && r.ci_low < 0.0 && r.ci_high > 0.0);
        let r = paired("c", "m", &[1.9, 2.0, 2.1], 10.0).unwrap();
        assert!(r.resolved && r.ci_low > 0.0 && r.reference_mean == 10.0);
        let r = paired("c", "m", &[-1.0, 2.0, 3.0], 10.0).unwrap();
        assert!(!r.resolved && r.ci_low < 0.0 && r.ci_high > 0.0);
        assert!(paired("c", "m", &[1.0], 0.0).is_none());
    }

    #[test]
    fn a_study_that_names_no_arm_or_binder_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let base = format!(
            "[coarse]\nclosure_file = \"x\"\nmould_diameter_m = 0.04\nspecimen_mass_kg = 0.02\ngyrations = 10\n{}[[binder]]\nname = \"b\"\neta_fl_pa_s = 0.24\n",
            include_str!("../tests/data/small_mould_mix.toml")
        );
        let check = |study: &str, expect: &str| {
            let p = dir.path().join("c.toml");
            std::fs::write(&p, format!("{base}{study}")).unwrap();
            let e = format!("{:#}", load(&p).unwrap_err());
            assert!(e.contains(expect), "{e}");
        };
        check("", "no [study] section");
        check(
            "[study]\nseeds = [1]\nphi_at_gyrations = [8]\n[[study.arm]]\nname = \"a\"\nbinder = \"zz\"\n[[study.contrast]]\nname = \"c\"\narm = \"a\"\nreference = \"a\"\n",
            "study.arm[0].binder \"zz\"",
        );
        check(
            "[study]\nseeds = [1]\nphi_at_gyrations = [8]\n[[study.arm]]\nname = \"a\"\nbinder = \"b\"\n[[study.contrast]]\nname = \"c\"\narm = \"a\"\nreference = \"q\"\n",
            "study.contrast[0].reference = \"q\" names no study.arm",
        );
        check(
            "[study]\nseeds = [1]\n[[study.arm]]\nname = \"a\"\nbinder = \"b\"\n[[study.contrast]]\nname = \"c\"\narm = \"a\"\nreference = \"a\"\n",
            "study.phi_at_gyrations has 30",
        );
    }
}
