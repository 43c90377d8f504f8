//! Markdown tables and RFC 4180 CSV, parsed here apart from the report's own writers, for the
//! tests that hold the published tables.

/// A table: its header cells and its rows' cells, trimmed.
#[derive(Debug, Clone)]
pub struct Table {
    /// The 1-based line of the header in its file (CSV: 1).
    pub line: usize,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// The column named `name`, if the table has one.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// Row `row`'s cell under `name`; panics naming both where the table lacks the column.
    pub fn cell<'a>(&'a self, row: &'a [String], name: &str) -> &'a str {
        let i = self
            .column(name)
            .unwrap_or_else(|| panic!("no column `{name}` in {:?}", self.header));
        &row[i]
    }

    /// The rows whose cell under `name` is `value`.
    pub fn rows_where<'a>(&'a self, name: &str, value: &str) -> Vec<&'a Vec<String>> {
        let i = self
            .column(name)
            .unwrap_or_else(|| panic!("no column `{name}` in {:?}", self.header));
        self.rows.iter().filter(|r| r[i] == value).collect()
    }
}

/// The cells of one markdown table line `| a | b\|c |`: split at unescaped pipes, `\|` kept as
/// `|`, trimmed.
fn md_cells(line: &str) -> Vec<String> {
    let inner = line.trim().trim_start_matches('|');
    let inner = inner.strip_suffix('|').unwrap_or(inner);
    let mut cells = vec![String::new()];
    let mut chars = inner.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => {
                cells.last_mut().unwrap().push('|');
                chars.next();
            }
            '|' => cells.push(String::new()),
            _ => cells.last_mut().unwrap().push(c),
        }
    }
    cells.into_iter().map(|c| c.trim().to_string()).collect()
}

/// Every markdown table of `text` (a header line, a `|---|` line, then rows), outside fenced
/// code blocks.
pub fn markdown(text: &str) -> Vec<Table> {
    let lines: Vec<&str> = text.lines().collect();
    let mut tables = Vec::new();
    let (mut i, mut fenced) = (0, false);
    while i < lines.len() {
        if lines[i].trim_start().starts_with("```") {
            fenced = !fenced;
            i += 1;
            continue;
        }
        let is_sep =
            |l: &str| l.starts_with('|') && l.chars().all(|c| matches!(c, '|' | '-' | ':' | ' '));
        if !fenced && lines[i].starts_with('|') && i + 1 < lines.len() && is_sep(lines[i + 1]) {
            let header = md_cells(lines[i]);
            let mut rows = Vec::new();
            let mut j = i + 2;
            while j < lines.len() && lines[j].starts_with('|') {
                let row = md_cells(lines[j]);
                assert_eq!(
                    row.len(),
                    header.len(),
                    "line {}: {} cells under {} headers",
                    j + 1,
                    row.len(),
                    header.len()
                );
                rows.push(row);
                j += 1;
            }
            tables.push(Table {
                line: i + 1,
                header,
                rows,
            });
            i = j;
        } else {
            i += 1;
        }
    }
    tables
}

/// One CSV record's fields (RFC 4180: quoted fields may hold commas, `""` is a quote).
fn csv_fields(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let (mut quoted, mut chars) = (false, line.chars().peekable());
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                fields.last_mut().unwrap().push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(String::new()),
            _ => fields.last_mut().unwrap().push(c),
        }
    }
    fields
}

/// A CSV file as a table (its first line the header); every record must have the header's
/// number of fields.
pub fn csv(text: &str) -> Table {
    let mut lines = text.lines();
    let header = csv_fields(lines.next().unwrap_or(""));
    let rows: Vec<Vec<String>> = lines.map(csv_fields).collect();
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len(), "CSV record {}: {r:?}", k + 2);
    }
    Table {
        line: 1,
        header,
        rows,
    }
}
