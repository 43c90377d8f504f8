//! Every table of docs/results.md, reactive.md, arm.md, ablation.md, reaching.md, tuning.md, benchmarks.md and archive.md is held by a committed file: the line
//! before each table is a marker, `<!-- table: SOURCE ... -->` or `<!-- table: prose -->`.
//!
//! - A SOURCE is a file under docs/ (a markdown or text file with markdown tables, or a CSV),
//!   optionally `FILE#HEADING`: only the tables under that heading. Every header of the docs
//!   table must be a header of a source table, and every row must be, cell for cell, a row of
//!   that source table (the docs may leave columns out and reorder them). Cells compare after
//!   dropping `**`, reading `−` as `-` and `8 016` as `8016`; a docs cell `X` also matches a
//!   source `X ± 0.000` (a zero spread), and a number with k decimals matches a CSV number that
//!   rounds to it.
//! - A docs column headed `output` names, in each row, the source file (of the marker's, by
//!   file name) that this row comes from.
//! - A docs row whose text cell reads `all` is the sum (`min …` columns: the minimum) of the
//!   source rows that agree with its other text cells.
//! - A `prose` table shows no measured-looking number in its rows (a decimal, a percentage, a
//!   ratio), link targets and code spans aside.
//! - A `measured YYYY-MM-DD` table is a measurement of that day that no committed file holds
//!   (the archive's earlier benchmarks); its marker must carry the date.
//!
//! - Every page's prose (every page directly under docs/ but the archive) is held too: each
//!   number is a number of a table row of the page or of a file its one
//!   `<!-- prose: FILE ... -->` marker names, or stands in a paragraph that carries the date it
//!   was measured and names the committed output it came from
//!   (`every_pages_prose_numbers_are_held`; what counts as a number: `stated_numbers`).
//!
//! The sources are themselves held: summary.md, statistics.csv and the reactive results are
//! regenerated or recomputed from their CSVs by `published.rs` and `reactive.rs`; the example
//! and benchmark outputs are what their commands printed (each named next to its table).

use std::path::{Path, PathBuf};

#[allow(dead_code)]
#[path = "common/tables.rs"]
mod tables;
use tables::Table;

fn docs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs")
}

/// A cell as compared: bold dropped, `−` read as `-`, digit groups joined, spaces trimmed.
fn norm(cell: &str) -> String {
    let s = cell
        .replace("**", "")
        .replace('−', "-")
        .replace(['\u{a0}', '\u{2009}', '\u{202f}'], " ");
    let chars: Vec<char> = s.chars().collect();
    let mut out = String::new();
    for (i, &c) in chars.iter().enumerate() {
        // "8 016": a space between a digit and exactly three digits that end the number.
        let grouped = c == ' '
            && i > 0
            && chars[i - 1].is_ascii_digit()
            && chars.len() > i + 3
            && chars[i + 1..i + 4].iter().all(char::is_ascii_digit)
            && chars.get(i + 4).is_none_or(|c| !c.is_ascii_digit());
        if !grouped {
            out.push(c);
        }
    }
    out.trim().to_string()
}

/// Whether the docs cell `doc` shows the source cell `src`.
fn shows(doc: &str, src: &str, csv: bool) -> bool {
    let (d, s) = (norm(doc), norm(src));
    if d == s {
        return true;
    }
    if let Some((mean, spread)) = s.split_once(" ± ")
        && spread.chars().all(|c| c == '0' || c == '.')
        && d == mean
    {
        return true;
    }
    if csv
        && let (Ok(x), Some(k)) = (s.parse::<f64>(), decimals(&d))
        && format!("{x:.k$}") == d
    {
        return true;
    }
    false
}

/// The number of decimals of a plain number, if `s` is one.
fn decimals(s: &str) -> Option<usize> {
    s.parse::<f64>().ok()?;
    Some(s.split_once('.').map_or(0, |(_, f)| f.len()))
}

/// A marker's source tables, with the file each came from and whether it is a CSV.
struct Source {
    file: String,
    csv: bool,
    table: Table,
}

fn sources(spec: &str, at: &str) -> Vec<Source> {
    let mut out = Vec::new();
    for item in spec.split_whitespace() {
        let (file, heading) = match item.split_once('#') {
            Some((f, h)) => (f, Some(h.replace('_', " "))),
            None => (item, None),
        };
        let path = docs().join(file);
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("{at}: source {}: {e}", path.display()));
        let name = Path::new(file)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        if file.ends_with(".csv") {
            out.push(Source {
                file: name,
                csv: true,
                table: tables::csv(&text),
            });
            continue;
        }
        // Under a heading: from the heading's line to the next heading of any level.
        let lines: Vec<&str> = text.lines().collect();
        let (from, to) = match &heading {
            None => (0, lines.len()),
            Some(h) => {
                let from = lines
                    .iter()
                    .position(|l| l.starts_with('#') && l.trim_start_matches('#').trim() == h)
                    .unwrap_or_else(|| panic!("{at}: no heading `{h}` in {file}"));
                let to = lines[from + 1..]
                    .iter()
                    .position(|l| l.starts_with('#'))
                    .map_or(lines.len(), |k| from + 1 + k);
                (from, to)
            }
        };
        for table in tables::markdown(&lines[from..to].join("\n")) {
            out.push(Source {
                file: name.clone(),
                csv: false,
                table,
            });
        }
    }
    assert!(!out.is_empty(), "{at}: `{spec}` holds no table");
    out
}

/// Is a cell text (a key), not a number?
fn is_text(cell: &str) -> bool {
    let c = norm(cell);
    !c.is_empty() && c.parse::<f64>().is_err() && c != "all"
}

/// Checks one docs row against the source tables; returns why it fails.
fn check_row(doc: &Table, row: &[String], srcs: &[Source]) -> Result<(), String> {
    let output = doc.column("output");
    let mut why = Vec::new();
    for src in srcs {
        if let Some(o) = output
            && norm(&row[o]) != src.file
        {
            continue;
        }
        // The docs columns in this source table (all of them but `output`).
        let cols: Option<Vec<(usize, usize)>> = doc
            .header
            .iter()
            .enumerate()
            .filter(|(i, _)| Some(*i) != output)
            .map(|(i, h)| {
                // A header the source repeats names no one column.
                let h = norm(h);
                let mut at = src
                    .table
                    .header
                    .iter()
                    .enumerate()
                    .filter(|(_, x)| **x == h);
                match (at.next(), at.next()) {
                    (Some((j, _)), None) => Some((i, j)),
                    _ => None,
                }
            })
            .collect();
        let Some(cols) = cols else {
            why.push(format!("{}: lacks a header (or repeats it)", src.file));
            continue;
        };
        let all: Vec<usize> = cols
            .iter()
            .filter(|(i, _)| norm(&row[*i]) == "all")
            .map(|&(i, _)| i)
            .collect();
        if all.is_empty() {
            let hit = src
                .table
                .rows
                .iter()
                .any(|s| cols.iter().all(|&(i, j)| shows(&row[i], &s[j], src.csv)));
            if hit {
                return Ok(());
            }
            why.push(format!("{}: no such row", src.file));
        } else {
            // A sum row: the source rows agreeing on the other text cells.
            let keys: Vec<(usize, usize)> = cols
                .iter()
                .copied()
                .filter(|(i, _)| !all.contains(i) && is_text(&row[*i]))
                .collect();
            let group: Vec<&Vec<String>> = src
                .table
                .rows
                .iter()
                .filter(|s| keys.iter().all(|&(i, j)| shows(&row[i], &s[j], src.csv)))
                .collect();
            if group.is_empty() {
                why.push(format!("{}: no rows to sum", src.file));
                continue;
            }
            let ok = cols
                .iter()
                .filter(|(i, _)| !all.contains(i) && !keys.iter().any(|(k, _)| k == i))
                .all(|&(i, j)| {
                    let v: Option<Vec<f64>> =
                        group.iter().map(|s| norm(&s[j]).parse().ok()).collect();
                    let Some(v) = v else { return false };
                    let agg = if doc.header[i].starts_with("min") {
                        v.iter().copied().fold(f64::INFINITY, f64::min)
                    } else {
                        v.iter().sum()
                    };
                    let d = norm(&row[i]);
                    decimals(&d).is_some_and(|k| format!("{agg:.k$}") == d)
                });
            if ok {
                return Ok(());
            }
            why.push(format!("{}: the sums differ", src.file));
        }
    }
    Err(why.join("; "))
}

/// Whether a prose cell shows a measured-looking number outside link targets `](…)` and code
/// spans: a decimal (`0.3`), a percentage (`45 %`) or a ratio (`30/30`). Names such as
/// "3 Obstacles" are not numbers.
fn prose_number(cell: &str) -> bool {
    let (mut code, mut link, mut prev) = (false, false, ' ');
    let mut plain = String::new();
    for c in cell.chars() {
        match c {
            '`' => code = !code,
            '(' if prev == ']' => link = true,
            ')' if link => link = false,
            c if !code && !link => plain.push(c),
            _ => {}
        }
        prev = c;
    }
    let chars: Vec<char> = plain.chars().collect();
    (1..chars.len()).any(|i| {
        let digit_before = chars[i - 1].is_ascii_digit();
        let digit_after = chars.get(i + 1).is_some_and(char::is_ascii_digit);
        match chars[i] {
            '.' | '/' => digit_before && digit_after,
            '%' => digit_before || (chars[i - 1] == ' ' && i > 1 && chars[i - 2].is_ascii_digit()),
            _ => false,
        }
    })
}

/// Checks every table of a docs file; returns the number of tables and rows checked and what
/// failed.
fn check_doc(name: &str) -> (usize, usize, Vec<String>) {
    check_tables(name, true)
}

/// Checks a docs file's tables: every one (`all`), or only those with a marker (README, whose
/// reference tables, configs and crates, are not results).
fn check_tables(name: &str, all: bool) -> (usize, usize, Vec<String>) {
    let text = std::fs::read_to_string(docs().join(name)).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let (mut n_tables, mut n_rows, mut failures) = (0, 0, Vec::new());
    for table in tables::markdown(&text) {
        let at = format!("docs/{name}:{}", table.line);
        let marker = lines[..table.line - 1]
            .iter()
            .rev()
            .find(|l| !l.trim().is_empty())
            .and_then(|l| l.trim().strip_prefix("<!-- table:"))
            .and_then(|l| l.strip_suffix("-->"))
            .map(str::trim);
        if marker.is_none() && !all {
            continue;
        }
        n_tables += 1;
        let Some(marker) = marker else {
            failures.push(format!(
                "{at}: no `<!-- table: … -->` marker before the table"
            ));
            continue;
        };
        if let Some(date) = marker.strip_prefix("measured ") {
            if !is_date(date) {
                failures.push(format!(
                    "{at}: `measured {date}` is not a date (YYYY-MM-DD)"
                ));
            }
            continue;
        }
        if marker == "prose" {
            for row in table
                .rows
                .iter()
                .filter(|r| r.iter().any(|c| prose_number(c)))
            {
                failures.push(format!("{at}: a prose table with a number: {row:?}"));
            }
            continue;
        }
        let mut names: Vec<String> = table.header.iter().map(|h| norm(h)).collect();
        names.sort();
        names.dedup();
        if names.len() != table.header.len() {
            failures.push(format!("{at}: a header repeats: {:?}", table.header));
            continue;
        }
        let srcs = sources(marker, &at);
        for row in &table.rows {
            n_rows += 1;
            if let Err(why) = check_row(&table, row, &srcs) {
                failures.push(format!("{at}: row {row:?} is not in {marker}: {why}"));
            }
        }
    }
    (n_tables, n_rows, failures)
}

#[test]
fn every_table_of_the_results_docs_is_held_by_a_committed_file() {
    let (t1, r1, mut failures) = check_doc("results.md");
    let (t2, r2, more) = check_doc("reactive.md");
    failures.extend(more);
    let mut t3 = 0;
    for page in [
        "arm.md",
        "ablation.md",
        "reaching.md",
        "archive.md",
        "tuning.md",
        "benchmarks.md",
    ] {
        let (t, _, more) = check_doc(page);
        failures.extend(more);
        t3 += t;
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    println!(
        "results.md: {t1} tables, {r1} rows; reactive.md: {t2} tables, {r2} rows; the rest {t3}"
    );
    assert!(
        t1 >= 6 && t2 >= 10 && t3 >= 30,
        "tables found: {t1}, {t2}, {t3}"
    );
}

/// README's results tables are held by docs/results/headline.md (which headline.py regenerates
/// from the committed runs, checked by crates/python/tests/test_readme.py), one per task; and
/// every number in the Results section's prose is a number of those tables.
#[test]
fn readme_results_are_held_by_the_committed_runs() {
    let (tables, rows, failures) = check_tables("../README.md", false);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        tables >= 3 && rows >= 10,
        "README results: {tables} tables, {rows} rows"
    );
    let readme = std::fs::read_to_string(docs().join("../README.md")).unwrap();
    let section = readme
        .split("\n## Results\n")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .expect("README has a Results section");
    let unheld = unheld_numbers(section, &["results/headline.md"]);
    assert!(
        unheld.is_empty(),
        "README's Results prose has numbers no table holds: {unheld:?}"
    );
}

/// README's prose outside its Results section states no measurement: no paragraph there holds a
/// decimal, a percentage or a ratio (what [`prose_number`] finds; a toolchain's or the viewer's
/// version, `Rust 1.95`, `rerun 0.36.3`, aside) unless it carries the date it was measured on. Results' numbers are held by
/// `readme_results_are_held_by_the_committed_runs`.
#[test]
fn readme_states_no_undated_measurement_outside_its_results() {
    let readme = std::fs::read_to_string(docs().join("../README.md")).unwrap();
    let (before, results) = readme
        .split_once("\n## Results\n")
        .expect("README has a Results section");
    let after = results.split_once("\n## ").map_or("", |(_, rest)| rest);
    let mut offending = Vec::new();
    for text in [before, after] {
        let mut fenced = false;
        let mut paragraph = String::new();
        for line in text.lines().chain([""]) {
            if line.starts_with("```") {
                fenced = !fenced;
            }
            let prose = !fenced
                && !line.starts_with("```")
                && !line.trim().is_empty()
                && !["|", "<!--", "#", "<img"]
                    .iter()
                    .any(|p| line.starts_with(p));
            if prose {
                paragraph.push_str(line);
                paragraph.push(' ');
                continue;
            }
            let unversioned = ["Rust ", "Python ", "rerun "]
                .iter()
                .fold(paragraph.clone(), |p, tool| strip_versions(&p, tool));
            if !has_date(&paragraph) && prose_number(&unversioned) {
                offending.push(paragraph.trim().to_string());
            }
            paragraph.clear();
        }
    }
    assert!(
        offending.is_empty(),
        "README paragraphs with an undated measurement:\n{}",
        offending.join("\n")
    );
}

/// `text` without the version numbers that follow `tool` (`Rust 1.95` → `Rust `).
fn strip_versions(text: &str, tool: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(at) = rest.find(tool) {
        let after = &rest[at + tool.len()..];
        let version = after
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap_or(after.len());
        out.push_str(&rest[..at + tool.len()]);
        rest = &after[version..];
    }
    out + rest
}

/// Whether `s` is a date, YYYY-MM-DD.
fn is_date(s: &str) -> bool {
    s.len() == 10
        && s.char_indices().all(|(i, c)| {
            if i == 4 || i == 7 {
                c == '-'
            } else {
                c.is_ascii_digit()
            }
        })
}

/// Whether `text` holds a date, YYYY-MM-DD.
fn has_date(text: &str) -> bool {
    (0..text.len().saturating_sub(9)).any(|i| text.get(i..i + 10).is_some_and(is_date))
}

#[test]
fn the_undated_measurement_check_catches_one() {
    assert!(prose_number("It runs at 5.4× PyBullet."));
    assert!(!prose_number(&strip_versions(
        "Rust 1.95 or newer",
        "Rust "
    )));
    assert!(has_date("measured on 2026-12-21, 5.4×"));
    assert!(!has_date("fits 2026 and 12-21"));
}

/// The pages whose prose [`prose_findings`] holds: every page directly under docs/ but the
/// archive, which keeps earlier measurements as they were.
fn prose_pages() -> Vec<String> {
    let mut pages: Vec<String> = std::fs::read_dir(docs())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".md") && n != "archive.md")
        .collect();
    pages.sort();
    pages
}

/// The sources a page's prose names in its marker, `<!-- prose: SOURCE ... -->` (files under
/// docs/); the page's own tables always count.
fn prose_sources(page: &str, text: &str) -> Result<Vec<String>, String> {
    let mut out = vec![page.to_string()];
    let mut markers = 0;
    for line in text.lines() {
        if let Some(rest) = line.trim().strip_prefix("<!-- prose:") {
            markers += 1;
            let spec = rest.trim_end_matches("-->");
            for file in spec.split_whitespace() {
                if !docs().join(file).is_file() {
                    return Err(format!(
                        "{page}: prose source {file} is not a file under docs/"
                    ));
                }
                out.push(file.to_string());
            }
        }
    }
    match markers {
        1 => Ok(out),
        n => Err(format!(
            "{page}: {n} `<!-- prose: SOURCE ... -->` markers; give exactly one, naming the files \
             its prose's numbers come from"
        )),
    }
}

/// The numbers a source holds: a markdown file's table rows (headers included), every number
/// of any other file (a CSV, a bench binary's printed output).
fn held_numbers(file: &str) -> Vec<String> {
    let text = std::fs::read_to_string(docs().join(file)).unwrap();
    if file.ends_with(".md") {
        let rows: Vec<&str> = text.lines().filter(|l| l.starts_with('|')).collect();
        numbers(&rows.join("\n"))
    } else {
        numbers(&text)
    }
}

/// The prose paragraphs of a page, each with its first line's number: code blocks, tables,
/// markers, headings and images left out.
fn paragraphs(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let (mut fenced, mut comment) = (false, false);
    let mut cur: Option<(usize, String)> = None;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        let skip = if trimmed.starts_with("```") {
            fenced = !fenced;
            true
        } else if comment || trimmed.starts_with("<!--") {
            comment = !trimmed.contains("-->");
            true
        } else {
            // HTML lines are prose too (a `<summary>`), all but images and bare tags.
            fenced
                || trimmed.is_empty()
                || ["|", "#", "<img", "![", "</", "<details", "<br"]
                    .iter()
                    .any(|p| trimmed.starts_with(p))
        };
        if skip {
            out.extend(cur.take());
            continue;
        }
        let (_, par) = cur.get_or_insert_with(|| (i + 1, String::new()));
        par.push_str(line);
        par.push(' ');
    }
    out.extend(cur);
    out
}

/// The code spans and link targets of `text`: where a paragraph names files.
fn named_paths(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let chars: Vec<char> = text.chars().collect();
    let (mut code, mut target) = (None::<String>, None::<String>);
    for (i, &c) in chars.iter().enumerate() {
        match (c, &mut code, &mut target) {
            ('`', Some(_), _) => out.extend(code.take()),
            ('`', None, None) => code = Some(String::new()),
            ('(', None, None) if i > 0 && chars[i - 1] == ']' => target = Some(String::new()),
            (')', None, Some(_)) => out.extend(target.take()),
            (c, Some(s), _) | (c, None, Some(s)) => s.push(c),
            _ => {}
        }
    }
    out
}

/// The folders under docs/ that hold committed outputs (runs, bench and example outputs), not
/// pages.
const OUTPUT_DIRS: [&str; 4] = ["results", "reactive", "benchmarks", "python"];

/// Whether the paragraph is a dated measurement: it carries a date (YYYY-MM-DD) and names, in a
/// code span or link, a committed output: a file under one of docs/'s [`OUTPUT_DIRS`] (a page
/// or a source file is not an output).
fn dated_with_output(par: &str, page_dir: &Path) -> bool {
    let outputs: Vec<PathBuf> = OUTPUT_DIRS
        .iter()
        .map(|d| docs().join(d).canonicalize().unwrap())
        .collect();
    has_date(par)
        && named_paths(par).iter().any(|p| {
            let p = p.split('#').next().unwrap_or("").trim();
            !p.is_empty()
                && [docs(), docs().join(".."), page_dir.to_path_buf()]
                    .iter()
                    .filter_map(|d| d.join(p).canonicalize().ok())
                    .any(|f| f.is_file() && outputs.iter().any(|o| f.starts_with(o)))
        })
}

/// The numbers a paragraph's prose states: code spans (commands, config values such as
/// `run.fits = 48`), link targets, dates, versions (`2.9.2`: two dots or more) and names
/// (digits joined to letters: `3-D`, `SB3`, `H100`, `PuckHit-v0`; a unit such as `40s` still
/// counts as a number) left out.
fn stated_numbers(par: &str) -> Vec<String> {
    let plain = regex_free_strip(par);
    let mut masked = String::new();
    let chars: Vec<char> = plain.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        if chars.len() >= i + 10 && is_date(&chars[i..i + 10].iter().collect::<String>()) {
            masked.push_str(" date ");
            i += 10;
        } else {
            masked.push(chars[i]);
            i += 1;
        }
    }
    const UNITS: &[&str] = &[
        "s", "ms", "us", "µs", "ns", "m", "mm", "cm", "km", "h", "min", "Hz", "kHz", "GB", "GiB",
        "MB", "MiB", "KB", "KiB", "k", "M", "G", "x",
    ];
    let chars: Vec<char> = norm(&masked).chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let signed = c == '-'
            && chars.get(i + 1).is_some_and(char::is_ascii_digit)
            && (i == 0 || !(chars[i - 1].is_alphanumeric() || chars[i - 1] == '-'));
        if !(c.is_ascii_digit() || signed) {
            i += 1;
            continue;
        }
        let start = i;
        i += 1;
        while i < chars.len()
            && (chars[i].is_ascii_digit()
                || (chars[i] == '.' && chars.get(i + 1).is_some_and(char::is_ascii_digit)))
        {
            i += 1;
        }
        let token: String = chars[start..i].iter().collect();
        let before = |k: usize| start.checked_sub(k).map(|j| chars[j]);
        let glued_before = before(1).is_some_and(|c| c.is_alphabetic() || c == '_')
            || (before(1) == Some('-') && before(2).is_some_and(char::is_alphabetic));
        let mut j = i;
        if chars.get(j) == Some(&'-') {
            j += 1;
        }
        let word: String = chars[j..]
            .iter()
            .take_while(|c| c.is_alphabetic() || **c == '_')
            .collect();
        // A word right after the digits (or after a hyphen) makes a name, unless it is a unit.
        let unit = j == i && UNITS.contains(&word.as_str());
        let glued_after = !(word.is_empty() || unit);
        let version = token.matches('.').count() >= 2;
        if !(glued_before || glued_after || version) {
            out.push(token);
        }
    }
    out
}

/// What is wrong with a page's prose: each number that neither a table row of its sources (its
/// own tables and those its `<!-- prose: -->` marker names) holds nor a dated paragraph that
/// names its committed output carries, as `page:line: number`.
fn prose_findings(page: &str, text: &str) -> Result<Vec<String>, String> {
    let sources = prose_sources(page, text)?;
    let held: Vec<String> = sources
        .iter()
        .flat_map(|s| {
            if s == page {
                let rows: Vec<&str> = text.lines().filter(|l| l.starts_with('|')).collect();
                numbers(&rows.join("\n"))
            } else {
                held_numbers(s)
            }
        })
        .collect();
    let page_dir = docs().join(page).parent().unwrap().to_path_buf();
    let mut out = Vec::new();
    for (line, par) in paragraphs(text) {
        if dated_with_output(&par, &page_dir) {
            continue;
        }
        for n in stated_numbers(&par) {
            if !held.contains(&n) {
                out.push(format!("{page}:{line}: {n}"));
            }
        }
    }
    Ok(out)
}

/// Every number in the prose of every page under docs/ (the archive aside) is held: a number of
/// a table row of the page or of a file its `<!-- prose: -->` marker names, or of a paragraph
/// that carries the date it was measured on and names the committed output it came from.
#[test]
fn every_pages_prose_numbers_are_held() {
    let mut failures = Vec::new();
    let pages = prose_pages();
    for page in &pages {
        let text = std::fs::read_to_string(docs().join(page)).unwrap();
        match prose_findings(page, &text) {
            Ok(found) => failures.extend(found),
            Err(e) => failures.push(e),
        }
    }
    assert!(pages.len() >= 8, "pages found: {pages:?}");
    assert!(
        failures.is_empty(),
        "numbers in the docs' prose that no named source holds ({}):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The probe: on every page, the first number the check holds, changed, is caught; a dated
/// paragraph whose output file is not committed is checked like any other.
#[test]
fn the_prose_check_catches_a_changed_number_on_every_page() {
    for page in prose_pages() {
        let text = std::fs::read_to_string(docs().join(page.as_str())).unwrap();
        let page_dir = docs();
        let (line, n) = paragraphs(&text)
            .into_iter()
            .filter(|(_, p)| !dated_with_output(p, &page_dir))
            .find_map(|(line, p)| stated_numbers(&p).first().map(|n| (line, n.clone())))
            .unwrap_or_else(|| panic!("{page}: no prose number to probe"));
        // The probe: the number with digits appended ("48" → "4897531") at one of its places
        // on the paragraph's lines (the first that is prose, not a code span).
        let lines: Vec<String> = text.lines().map(norm).collect();
        let end = (line - 1..lines.len())
            .find(|&i| lines[i].trim().is_empty())
            .unwrap_or(lines.len());
        let changed = format!("{n}97531");
        let caught = (line - 1..end).any(|i| {
            lines[i].match_indices(n.as_str()).any(|(at, _)| {
                let mut probe = lines.clone();
                probe[i].insert_str(at + n.len(), "97531");
                prose_findings(&page, &probe.join("\n"))
                    .unwrap()
                    .iter()
                    .any(|f| f.ends_with(&format!(": {changed}")))
            })
        });
        assert!(
            caught,
            "{page}: {n} (line {line}) changed to {changed} is not caught"
        );
    }
    let par = "Measured on 2026-12-21 (`docs/benchmarks/no_such_output.txt`): 5.4× PyBullet.";
    assert!(!dated_with_output(par, &docs()));
    assert!(dated_with_output(
        "Measured on 2026-12-21 (`docs/results/tuning/ceiling.csv`): 5.4×.",
        &docs()
    ));
    assert!(
        !dated_with_output(
            "Measured on 2026-12-21 ([the archive](archive.md)): 5.4×.",
            &docs()
        ),
        "a page is not an output"
    );
    assert_eq!(
        stated_numbers(
            "3-D, SB3, H100, `run.fits = 48`, 2.9.2, 2026-12-21, 40 s, 40s, −925.7 and 8 016 steps"
        ),
        ["40", "40", "-925.7", "8016"]
    );
}

/// The numbers of `text` (`−` read as `-`, digit groups joined).
fn numbers(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    for c in norm(text).chars().chain([' ']) {
        if c.is_ascii_digit() || (c == '.' && !cur.is_empty()) || (c == '-' && cur.is_empty()) {
            cur.push(c);
        } else {
            if cur.chars().any(|c| c.is_ascii_digit()) {
                out.push(cur.trim_end_matches('.').to_string());
            }
            cur.clear();
        }
    }
    out
}

/// The numbers of `text`'s prose (its table rows, markers, code blocks, code spans and link
/// targets left out) that no table row of the `sources` (files under docs/) shows.
fn unheld_numbers(text: &str, sources: &[&str]) -> Vec<String> {
    let table_rows = |t: &str| -> String {
        t.lines()
            .filter(|l| l.starts_with('|'))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let held: Vec<String> = sources
        .iter()
        .flat_map(|s| {
            let t = std::fs::read_to_string(docs().join(s)).unwrap();
            numbers(&table_rows(&t))
        })
        .collect();
    let mut fenced = false;
    let prose: String = text
        .lines()
        .filter(|l| {
            if l.starts_with("```") {
                fenced = !fenced;
                return false;
            }
            !fenced && !l.starts_with('|') && !l.starts_with("<!--") && !l.starts_with('#')
        })
        .collect::<Vec<_>>()
        .join("\n");
    // Link targets and code spans name files and commands, not results.
    numbers(&regex_free_strip(&prose))
        .into_iter()
        .filter(|n| !held.contains(n) && !["95", "3", "6"].contains(&n.as_str()))
        .collect()
}

/// `text` without its code spans and link targets.
fn regex_free_strip(text: &str) -> String {
    let mut out = String::new();
    let (mut code, mut target) = (false, false);
    let chars: Vec<char> = text.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        match c {
            '`' => code = !code,
            '(' if !code && i > 0 && chars[i - 1] == ']' => target = true,
            ')' if target => target = false,
            _ if !code && !target => out.push(c),
            _ => {}
        }
    }
    out
}

/// The checker itself: a mistyped cell, a header the source lacks, a wrong sum, a number in a
/// prose table and a missing marker are each caught.
#[test]
fn the_checker_catches_a_mistyped_cell() {
    let dir = std::env::temp_dir().join(format!("cep-rl-docs-tables-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let src = "| member | seed | return | steps |\n|---|---|---|---|\n| A | 0 | -1.5 ± 0.000 | 8016 |\n| A | 1 | -2.0 ± 0.1 | 4 |\n";
    std::fs::write(dir.join("src.md"), src).unwrap();
    let srcs = sources(&format!("{}/src.md", dir.display()), "test");
    let doc = |header: &[&str], row: &[&str]| {
        let t = Table {
            line: 1,
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: vec![row.iter().map(|s| s.to_string()).collect()],
        };
        check_row(&t, &t.rows[0], &srcs)
    };
    assert!(doc(&["member", "return", "steps"], &["A", "−1.5", "8 016"]).is_ok());
    assert!(doc(&["member", "return"], &["A", "-1.6"]).is_err());
    assert!(
        doc(&["member", "return"], &["A", "-2.0"]).is_err(),
        "a spread of 0.1 dropped"
    );
    assert!(doc(&["member", "wall"], &["A", "1"]).is_err());
    assert!(doc(&["member", "seed", "steps"], &["A", "all", "8020"]).is_ok());
    assert!(doc(&["member", "seed", "steps"], &["A", "all", "8021"]).is_err());
    assert!(prose_number("ablation 0.03") && prose_number("45 %") && prose_number("30/30"));
    assert!(!prose_number("3 Obstacles ![](a/1_obstacle.png) `x=0.5`"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// docs/reactive/paper.md is the paper's two tables as printed: every cell against the LaTeX
/// source, where it is at hand (`CEP_PAPER_TEX`, or ../shared/paper/ next to the repository;
/// skipped with a printed reason elsewhere, e.g. on CI).
#[test]
fn the_paper_tables_are_the_papers() {
    let tex = std::env::var_os("CEP_PAPER_TEX")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../../shared/paper/composable_energy_policies.tex")
        });
    let Ok(tex) = std::fs::read_to_string(&tex) else {
        println!(
            "skipped: no paper source at {} (set CEP_PAPER_TEX)",
            tex.display()
        );
        return;
    };
    // The LaTeX rows of the two tables: "Method~\cite{…} & 100/100 & … \\", in print order.
    let strip = |cell: &str| {
        let mut c = cell.trim().replace("\\textbf{", "").replace('}', "");
        if let Some(i) = c.find("~\\cite") {
            c.truncate(i);
        }
        c.replace("(Ours)", "")
            .replace("\\\\", "")
            .trim()
            .to_string()
    };
    let rows: Vec<Vec<String>> = tex
        .lines()
        .filter(|l| l.contains("/100") && l.contains('&'))
        .map(|l| l.split('&').map(strip).collect())
        .collect();
    assert_eq!(rows.len(), 6, "the paper's 3-D and 6-D rows");
    let paper =
        tables::markdown(&std::fs::read_to_string(docs().join("reactive/paper.md")).unwrap());
    let ours: Vec<&Vec<String>> = paper.iter().flat_map(|t| &t.rows).collect();
    assert_eq!(ours.len(), 6);
    for (theirs, ours) in rows.iter().zip(ours) {
        assert_eq!(theirs, ours, "paper.md against the paper");
    }
}
