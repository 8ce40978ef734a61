//! A CSV table read for plotting (results.csv, optima.csv): a header and rows of fields,
//! every error naming the file, and the line or column.

use std::path::{Path, PathBuf};

use crate::error::{CliError, CliResult};

/// A CSV file: its header and its rows (fields as text), with the line of each row.
#[derive(Debug, Clone)]
pub struct Table {
    /// The file, for messages.
    pub path: PathBuf,
    /// Column names.
    pub header: Vec<String>,
    /// (line number, fields) of each non-empty row.
    pub rows: Vec<(usize, Vec<String>)>,
}

/// Splits one CSV line; fields may be double-quoted (`""` is a quote inside one).
fn split_line(line: &str) -> Vec<String> {
    let mut fields = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(std::mem::take(&mut field).trim().to_string()),
            _ => field.push(c),
        }
    }
    fields.push(field.trim().to_string());
    fields
}

impl Table {
    /// Reads `path`: a header line, then rows with as many fields.
    pub fn read(path: &Path) -> CliResult<Table> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| CliError::bad(format!("{}: cannot read: {e}", path.display())))?;
        let mut lines = text.lines().enumerate();
        let header = match lines.next() {
            Some((_, h)) if !h.trim().is_empty() => split_line(h),
            _ => {
                return Err(CliError::bad(format!(
                    "{}: empty; expected a header line of column names",
                    path.display()
                )))
            }
        };
        let mut rows = Vec::new();
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let fields = split_line(line);
            if fields.len() != header.len() {
                return Err(CliError::bad(format!(
                    "{}: line {}: {} fields, expected {} (one per column of the header)",
                    path.display(),
                    i + 1,
                    fields.len(),
                    header.len()
                )));
            }
            rows.push((i + 1, fields));
        }
        if rows.is_empty() {
            return Err(CliError::bad(format!(
                "{}: no rows below the header",
                path.display()
            )));
        }
        Ok(Table {
            path: path.to_path_buf(),
            header,
            rows,
        })
    }

    /// The index of column `name`, if the table has it.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The index of column `name`; its absence is bad input naming the file, the column
    /// and what it is needed for.
    pub fn column(&self, name: &str, needed_for: &str) -> CliResult<usize> {
        self.find(name).ok_or_else(|| {
            CliError::bad(format!(
                "{}: no column `{name}` ({needed_for}); the columns are: {}",
                self.path.display(),
                self.header.join(", ")
            ))
        })
    }

    /// The number in column `col` of row `row`: `None` for an empty field, `null` or
    /// `NaN` (a figure the run could not give); anything else not a number is bad input
    /// naming the file, line and column.
    pub fn number(&self, row: usize, col: usize) -> CliResult<Option<f64>> {
        let (line, fields) = &self.rows[row];
        let text = fields[col].as_str();
        if text.is_empty() || text.eq_ignore_ascii_case("null") || text.eq_ignore_ascii_case("nan")
        {
            return Ok(None);
        }
        text.parse::<f64>().map(Some).map_err(|_| {
            CliError::bad(format!(
                "{}: line {line}: column `{}` is `{text}`, expected a number",
                self.path.display(),
                self.header[col]
            ))
        })
    }

    /// Like [`Table::number`], but the value must be there (an axis value).
    pub fn required_number(&self, row: usize, col: usize) -> CliResult<f64> {
        self.number(row, col)?.ok_or_else(|| {
            CliError::bad(format!(
                "{}: line {}: column `{}` is empty, expected a number",
                self.path.display(),
                self.rows[row].0,
                self.header[col]
            ))
        })
    }

    /// The text in column `col` of row `row`.
    pub fn text(&self, row: usize, col: usize) -> &str {
        &self.rows[row].1[col]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_fields_keep_their_commas_and_quotes() {
        assert_eq!(
            split_line(r#"1,"a,b","say ""hi""", 2.5"#),
            vec!["1", "a,b", r#"say "hi""#, "2.5"]
        );
    }

    #[test]
    fn a_short_row_and_a_missing_column_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.csv");
        std::fs::write(&path, "run,model,x\n0,lumped,1\n1,lumped\n").unwrap();
        let e = Table::read(&path).unwrap_err().to_string();
        assert!(e.contains("results.csv: line 3"), "{e}");
        std::fs::write(&path, "run,model,x\n0,lumped,1\n1,lumped,zz\n2,lumped,\n").unwrap();
        let t = Table::read(&path).unwrap();
        let e = t.column("y", "the plotted figure").unwrap_err().to_string();
        assert!(e.contains("results.csv: no column `y`"), "{e}");
        assert_eq!(t.number(0, 2).unwrap(), Some(1.0));
        assert_eq!(t.number(2, 2).unwrap(), None);
        let e = t.number(1, 2).unwrap_err().to_string();
        assert!(e.contains("line 3: column `x` is `zz`"), "{e}");
    }
}
