//! Mutations of a CSV table (a shear-cell `sweep.csv`) for fuzzing its reader (issue 9).
//! The tables our binaries write hold no quoted fields, so a line is split at commas.
use proptest::prelude::*;

#[derive(Debug, Clone)]
pub enum CsvEdit {
    /// Replace the cell at (row, column) of the data rows by this text.
    Cell(u64, u64, String),
    /// Multiply the numeric cell at (row, column) by this factor.
    Scale(u64, u64, f64),
    /// Remove this column (header and cells).
    DropColumn(u64),
    /// Remove this data row's last cells (a ragged row).
    Ragged(u64, u64),
    /// Cut the text at this byte.
    Truncate(u64),
    /// Remove the header line.
    NoHeader,
}

/// The edited text and the column the edit touched (None when none is known).
#[derive(Debug, Clone)]
pub struct EditedCsv {
    pub text: String,
    pub column: Option<String>,
}

pub fn cell_text() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("NaN".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just(String::new()),
        Just("-1".to_string()),
        Just("0".to_string()),
        Just("1e400".to_string()),
        Just("true".to_string()),
        "[a-z0-9.e+-]{1,8}",
    ]
}

pub fn csv_edit() -> impl Strategy<Value = CsvEdit> {
    prop_oneof![
        4 => (any::<u64>(), any::<u64>(), cell_text()).prop_map(|(r, c, t)| CsvEdit::Cell(r, c, t)),
        4 => (any::<u64>(), any::<u64>(), crate::mutate::scale_factor())
            .prop_map(|(r, c, f)| CsvEdit::Scale(r, c, f)),
        1 => any::<u64>().prop_map(CsvEdit::DropColumn),
        1 => (any::<u64>(), any::<u64>()).prop_map(|(r, k)| CsvEdit::Ragged(r, k)),
        1 => any::<u64>().prop_map(CsvEdit::Truncate),
        1 => Just(CsvEdit::NoHeader),
    ]
}

pub fn apply_csv(text: &str, e: &CsvEdit) -> EditedCsv {
    use crate::mutate::pos;
    let mut lines: Vec<Vec<String>> = text
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let header = lines[0].clone();
    let rows = lines.len() - 1;
    let mut column = None;
    match e {
        CsvEdit::Cell(r, c, t) if rows > 0 => {
            let (r, c) = (1 + pos(*r, rows), pos(*c, header.len()));
            lines[r][c] = t.clone();
            column = Some(header[c].clone());
        }
        CsvEdit::Scale(r, c, f) if rows > 0 => {
            let (r, c) = (1 + pos(*r, rows), pos(*c, header.len()));
            if let Ok(v) = lines[r][c].parse::<f64>() {
                lines[r][c] = format!("{}", v * f);
                column = Some(header[c].clone());
            }
        }
        CsvEdit::DropColumn(c) => {
            let c = pos(*c, header.len());
            for l in &mut lines {
                if c < l.len() {
                    l.remove(c);
                }
            }
            column = Some(header[c].clone());
        }
        CsvEdit::Ragged(r, k) if rows > 0 => {
            let r = 1 + pos(*r, rows);
            let keep = pos(*k, header.len());
            lines[r].truncate(keep);
        }
        CsvEdit::Truncate(at) => {
            let at = pos(*at, text.len() + 1);
            return EditedCsv {
                text: String::from_utf8_lossy(&text.as_bytes()[..at]).into_owned(),
                column: None,
            };
        }
        CsvEdit::NoHeader => {
            lines.remove(0);
        }
        _ => {}
    }
    let mut out: String = lines.iter().map(|l| l.join(",") + "\n").collect();
    if !text.ends_with('\n') {
        out.pop();
    }
    EditedCsv { text: out, column }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_and_column_edits_land_where_they_say() {
        let t = "a,b\n1,2\n3,4\n";
        let e = apply_csv(t, &CsvEdit::Cell(1, 1, "NaN".into()));
        assert_eq!(e.text, "a,b\n1,2\n3,NaN\n");
        assert_eq!(e.column.as_deref(), Some("b"));
        let e = apply_csv(t, &CsvEdit::Scale(0, 0, -1.0));
        assert_eq!(e.text, "a,b\n-1,2\n3,4\n");
        let e = apply_csv(t, &CsvEdit::DropColumn(0));
        assert_eq!(e.text, "b\n2\n4\n");
        assert_eq!(apply_csv(t, &CsvEdit::NoHeader).text, "1,2\n3,4\n");
        assert_eq!(apply_csv(t, &CsvEdit::Truncate(5)).text, "a,b\n1");
    }
}
