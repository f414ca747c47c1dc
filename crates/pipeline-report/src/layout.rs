//! Where one preset's stage outputs are (`RESULTS/fine|fit|compaction/PRESET`), which of
//! them the report reads, and the report's input hash over them.
use anyhow::{Context, Result};
use stage::files::sha256_file;
use std::path::{Component, Path, PathBuf};

/// The paper's Table 2 (the report's "paper" column), carried in the binary so that the
/// report needs nothing outside the results folder and the config.
pub const PAPER_TABLE2: &str = include_str!("../../../reference/paper-table2.toml");
/// The name the report lists the carried table under.
pub const PAPER_TABLE2_NAME: &str = "reference/paper-table2.toml";

/// What changes the report's text apart from its inputs: this crate's version and the
/// layout of the report (bump [`REPORT_FORMAT`] with any change of the text the code
/// writes), in the input hash, so a new report code rewrites the report once.
pub const REPORT_FORMAT: u32 = 1;

/// The compactor's trend and pairs outputs (`NAME.csv` and `NAME.provenance.json`), which
/// summaries older than them lack.
pub const TREND_FILES: [&str; 2] = ["viscosity_trend", "pairs"];

/// The paths of one preset's outputs.
#[derive(Debug, Clone)]
pub struct Layout {
    pub config: PathBuf,
    pub preset: String,
    /// The report file (REPORT.md); relative links in it are taken from its folder.
    pub out: PathBuf,
    pub fine: PathBuf,
    pub fit: PathBuf,
    pub coarse: PathBuf,
    pub sweep_csv: PathBuf,
    pub closure: PathBuf,
    /// The config's `[[binder]]` names, in its order.
    pub binders: Vec<String>,
}

impl Layout {
    pub fn new(config: &Path, preset: &str, results: &Path, out: &Path) -> Result<Layout> {
        let text = std::fs::read_to_string(config)
            .with_context(|| format!("reading the config {}", config.display()))?;
        let table: toml::Table = text
            .parse()
            .with_context(|| format!("config {}: not TOML", config.display()))?;
        let binders = match table.get("binder") {
            None => Vec::new(),
            Some(toml::Value::Array(list)) => list
                .iter()
                .enumerate()
                .map(|(i, b)| {
                    b.get("name")
                        .and_then(|n| n.as_str())
                        .map(str::to_string)
                        .with_context(|| {
                            format!("config {}: binder[{i}] has no name", config.display())
                        })
                })
                .collect::<Result<_>>()?,
            Some(_) => anyhow::bail!(
                "config {}: `binder` must be an array of tables ([[binder]])",
                config.display()
            ),
        };
        let fine = results.join("fine").join(preset);
        let fit = results.join("fit").join(preset);
        Ok(Layout {
            config: config.to_path_buf(),
            preset: preset.to_string(),
            out: out.to_path_buf(),
            sweep_csv: fine.join("sweep.csv"),
            closure: fit.join("closure.toml"),
            coarse: results.join("compaction").join(preset),
            fine,
            fit,
            binders,
        })
    }

    /// `COARSE/NAME.csv`: a binder's curve, or the `summary`, or one of [`TREND_FILES`].
    pub fn coarse_csv(&self, name: &str) -> PathBuf {
        self.coarse.join(format!("{name}.csv"))
    }

    /// The provenance of [`Layout::coarse_csv`]`(name)`.
    pub fn coarse_provenance(&self, name: &str) -> PathBuf {
        self.coarse.join(format!("{name}.provenance.json"))
    }

    pub fn sweep_provenance(&self) -> PathBuf {
        self.fine.join("provenance.json")
    }

    /// The trend and pairs files (written by every `compactor summary` since they exist).
    pub fn trend_files(&self) -> Vec<PathBuf> {
        TREND_FILES
            .iter()
            .flat_map(|n| [self.coarse_csv(n), self.coarse_provenance(n)])
            .collect()
    }

    /// Every file the report reads, in a fixed order (the trend files where present).
    pub fn inputs(&self) -> Vec<PathBuf> {
        let mut files = vec![
            self.config.clone(),
            self.sweep_csv.clone(),
            self.sweep_provenance(),
            self.closure.clone(),
            self.fit.join("residuals.provenance.json"),
        ];
        for b in &self.binders {
            files.push(self.coarse_csv(b));
            files.push(self.coarse_provenance(b));
        }
        files.push(self.coarse_csv("summary"));
        files.push(self.coarse_provenance("summary"));
        files.extend(self.trend_files().into_iter().filter(|p| p.exists()));
        files
    }

    /// The figures the report shows, with their titles.
    pub fn figures(&self) -> Vec<(&'static str, PathBuf)> {
        let plots = self.fit.join("plots");
        vec![
            (
                "Fig. 5 analogue: mu_eff against K",
                plots.join("fig5_mu_eff_vs_k.png"),
            ),
            (
                "Fig. 5 analogue: phi against K",
                plots.join("fig5_phi_vs_k.png"),
            ),
            (
                "Fig. 6 analogue: mu_eff / K against phi",
                plots.join("fig6_mu_over_k_vs_phi.png"),
            ),
            (
                "Fig. 7 analogue: compaction curves",
                self.coarse.join("compaction_curves.png"),
            ),
            (
                "Compaction slope against binder viscosity",
                self.coarse.join("slope_vs_viscosity.png"),
            ),
        ]
    }

    /// `path` as a link from the report's folder.
    pub fn link(&self, path: &Path) -> String {
        let from = absolute(&self.out);
        relative(path, from.parent().unwrap_or(Path::new("/")))
    }

    /// The files the report needs that are missing (the figures may be: "not drawn").
    pub fn missing(&self) -> Vec<PathBuf> {
        self.inputs().into_iter().filter(|p| !p.exists()).collect()
    }
}

/// SHA-256 of a file, or `missing`.
pub fn sha256_or_missing(path: &Path) -> String {
    sha256_file(path).unwrap_or_else(|_| "missing".into())
}

/// What identifies the report's own code in its input hash and its list of inputs.
pub fn report_code() -> String {
    format!("{} (report format {REPORT_FORMAT})", crate::CODE_VERSION)
}

/// The report's input hash: the preset, the report code, the carried Table 2, then each
/// input and figure as its path (as given) and its SHA-256 (or `missing`). A report whose
/// recorded hash equals this one is current and is not rewritten.
pub fn input_hash(layout: &Layout) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(layout.preset.as_bytes());
    h.update(report_code().as_bytes());
    h.update(PAPER_TABLE2_NAME.as_bytes());
    h.update(stage::files::sha256_bytes(PAPER_TABLE2.as_bytes()).as_bytes());
    let figures = layout.figures().into_iter().map(|(_, p)| p);
    for f in layout.inputs().into_iter().chain(figures) {
        h.update(f.to_string_lossy().as_bytes());
        h.update(sha256_or_missing(&f).as_bytes());
    }
    stage::files::hex(&h.finalize())
}

/// `path` made absolute against the working directory and normalised lexically (`.` and
/// `..` resolved, symbolic links not followed), as Python's `os.path.abspath`.
pub fn absolute(path: &Path) -> PathBuf {
    let joined = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(path)
    };
    let mut out = PathBuf::from("/");
    for c in joined.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::Normal(n) => out.push(n),
            _ => {}
        }
    }
    out
}

/// `path` relative to the folder `start`, lexically (Python's `os.path.relpath`).
pub fn relative(path: &Path, start: &Path) -> String {
    let (p, s) = (absolute(path), absolute(start));
    let pc: Vec<_> = p.components().collect();
    let sc: Vec<_> = s.components().collect();
    let common = pc.iter().zip(&sc).take_while(|(a, b)| a == b).count();
    let mut parts: Vec<String> = vec!["..".to_string(); sc.len() - common];
    parts.extend(
        pc[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    if parts.is_empty() {
        ".".into()
    } else {
        parts.join("/")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cases are `os.path.relpath` on CPython 3.11.
    #[test]
    fn relative_paths_match_python() {
        let r = |p: &str, s: &str| relative(Path::new(p), Path::new(s));
        assert_eq!(r("/a/b/c.csv", "/a"), "b/c.csv");
        assert_eq!(r("/a/b/c.csv", "/a/d"), "../b/c.csv");
        assert_eq!(r("/a/b", "/a/b"), ".");
        assert_eq!(r("/a/./x/../b.png", "/a/q/r"), "../../b.png");
    }

    #[test]
    fn binders_come_from_the_config_in_order() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = dir.path().join("c.toml");
        std::fs::write(&cfg, "[[binder]]\nname = \"b\"\n[[binder]]\nname = \"a\"\n").unwrap();
        let l = Layout::new(&cfg, "tiny", dir.path(), &dir.path().join("R.md")).unwrap();
        assert_eq!(l.binders, ["b", "a"]);
        assert_eq!(l.link(&l.sweep_csv), "fine/tiny/sweep.csv");
        std::fs::write(&cfg, "[[binder]]\nviscosity = 1\n").unwrap();
        let e = Layout::new(&cfg, "tiny", dir.path(), &dir.path().join("R.md")).unwrap_err();
        assert!(format!("{e:#}").contains("binder[0] has no name"), "{e:#}");
    }
}
