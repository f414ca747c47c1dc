//! The stage CSVs as polars frames, and the report's table work on them: the curves of all
//! binders stacked into one long table and grouped by binder (each run's wall time is its
//! last row's), joined onto the config's binder list (a binder without a curve stays, as
//! not run), and the column sums of the wall-time section.
//!
//! Every CSV is read with all columns as text (no type inference): the report prints some
//! cells as the files hold them (gyration counts, verdicts, eta_fl bounds), and parses the
//! others as Python's `float()` did ([`crate::pyformat::parse`]), so that an empty or
//! unparsable cell prints `-` instead of failing the report.
use crate::pyformat::parse;
use anyhow::{Context, Result};
// Named imports: the prelude's PolarsContext would clash with anyhow::Context.
use polars::prelude::{Column, CsvReadOptions, DataFrame, DataFrameJoinOps, SerReader};
use std::path::{Path, PathBuf};

/// One CSV file as text columns.
#[derive(Debug, Clone)]
pub struct Table {
    pub path: PathBuf,
    pub frame: DataFrame,
}

impl Table {
    pub fn read(path: &Path) -> Result<Table> {
        let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        let frame = CsvReadOptions::default()
            .with_has_header(true)
            // Schema from zero rows: every column is text.
            .with_infer_schema_length(Some(0))
            .into_reader_with_file_handle(std::io::Cursor::new(bytes))
            .finish()
            .with_context(|| format!("{}: not a readable CSV", path.display()))?;
        Ok(Table {
            path: path.to_path_buf(),
            frame,
        })
    }

    pub fn rows(&self) -> usize {
        self.frame.height()
    }

    /// The cell as the file holds it; `None` for an empty cell or a column the file lacks.
    pub fn text(&self, row: usize, column: &str) -> Option<String> {
        let col = self.frame.column(column).ok()?;
        col.str().ok()?.get(row).map(str::to_string)
    }

    /// The cell as written, empty if absent (Python's `r[column]` printed raw).
    pub fn raw(&self, row: usize, column: &str) -> String {
        self.text(row, column).unwrap_or_default()
    }

    /// The cell as a number (`None`: empty, absent or not a number).
    pub fn number(&self, row: usize, column: &str) -> Option<f64> {
        self.text(row, column).as_deref().and_then(parse)
    }

    /// The cell as a number printed with a Python format `spec`, `-` where it is none.
    pub fn formatted(&self, row: usize, column: &str, spec: &str) -> String {
        crate::pyformat::fmt(self.number(row, column), spec)
    }

    /// The sum of a column over the rows, in row order (unparsable cells count as NaN, as
    /// Python's float() would have failed on them; here they make the sum NaN instead).
    pub fn sum(&self, column: &str) -> Result<f64> {
        let col = self
            .frame
            .column(column)
            .with_context(|| format!("{}: no column `{column}`", self.path.display()))?;
        let values = col.str()?;
        Ok(values
            .iter()
            .map(|v| v.and_then(parse).unwrap_or(f64::NAN))
            .fold(0.0, |acc, v| acc + v))
    }
}

/// The wall seconds of each binder's run (its curve's last `wall_s`), for the config's
/// binders in their order: `None` for a binder without a curve file, NaN for an empty curve.
///
/// The curves are stacked into one long table with a `binder` column, grouped by binder
/// (in the stacking order) for each group's last `wall_s`, and joined onto the binder list.
pub fn run_wall_seconds(
    binders: &[String],
    curve: impl Fn(&str) -> PathBuf,
) -> Result<Vec<Option<f64>>> {
    let mut long: Option<DataFrame> = None;
    let mut present = Vec::new();
    for b in binders {
        let path = curve(b);
        if !path.exists() {
            continue;
        }
        present.push(b.clone());
        let t = Table::read(&path)?;
        let mut part = t
            .frame
            .select(["wall_s"])
            .with_context(|| format!("{}: no column `wall_s`", path.display()))?;
        part.with_column(Column::new(
            "binder".into(),
            vec![b.as_str(); part.height()],
        ))?;
        match long.as_mut() {
            None => long = Some(part),
            Some(l) => {
                l.vstack_mut_owned(part)?;
            }
        }
    }
    let Some(long) = long else {
        return Ok(vec![None; binders.len()]);
    };
    let listed = DataFrame::new_infer_height(vec![Column::new(
        "binder".into(),
        binders.iter().map(String::as_str).collect::<Vec<_>>(),
    )])?;
    let joined = listed.left_join(&last_by_binder(&long)?, ["binder"], ["binder"])?;
    let walls = joined.column("wall_s_last")?.str()?.clone();
    let names = joined.column("binder")?.str()?.clone();
    Ok((0..joined.height())
        .map(|i| {
            let name = names.get(i).unwrap_or_default();
            present
                .iter()
                .any(|p| p == name)
                .then(|| walls.get(i).and_then(parse).unwrap_or(f64::NAN))
        })
        .collect())
}

/// Each binder's last row's `wall_s` (column `wall_s_last`), groups in order of appearance.
// polars' eager group-by aggregations are marked deprecated in favour of the lazy API; the
// lazy feature pulls an HTTP and cloud stack into the build (about 5 minutes of a cold
// build here, ../CRATES.md's measurement), for one `last` per group.
#[allow(deprecated)]
fn last_by_binder(long: &DataFrame) -> Result<DataFrame> {
    Ok(long
        .group_by_stable(["binder"])?
        .select(["wall_s"])
        .last()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_read_as_written() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        std::fs::write(&p, "a,b,c\n1e-5,,x y\n0020,2.5,z\n").unwrap();
        let t = Table::read(&p).unwrap();
        assert_eq!(t.rows(), 2);
        assert_eq!(t.raw(0, "a"), "1e-5");
        assert_eq!(t.raw(1, "a"), "0020");
        assert_eq!(t.text(0, "b"), None);
        assert_eq!(t.number(1, "b"), Some(2.5));
        assert_eq!(t.text(0, "missing"), None);
        assert_eq!(t.raw(0, "c"), "x y");
        assert_eq!(t.sum("a").unwrap(), 1e-5 + 20.0);
    }

    #[test]
    fn each_binder_gets_its_last_wall_time_and_missing_ones_none() {
        let dir = tempfile::tempdir().unwrap();
        let write = |b: &str, body: &str| {
            std::fs::write(dir.path().join(format!("{b}.csv")), body).unwrap()
        };
        write("b1", "gyration,wall_s\n1,3.0\n2,7.5\n");
        write("b3", "gyration,wall_s\n1,1.0\n");
        write("b4", "gyration,wall_s\n");
        let binders: Vec<String> = ["b3", "b2", "b1", "b4"].map(String::from).to_vec();
        let w = run_wall_seconds(&binders, |b| dir.path().join(format!("{b}.csv"))).unwrap();
        assert_eq!(w[0], Some(1.0));
        assert_eq!(w[1], None);
        assert_eq!(w[2], Some(7.5));
        assert!(w[3].unwrap().is_nan());
    }
}
