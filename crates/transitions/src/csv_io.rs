//! CSV import and export: one transition a row,
//! `episode,step,s0..s{d-1},action,reward,ns0..ns{d-1},status`.
//!
//! The CSV text starts with its column row, so any plain reader (`pandas.read_csv(path)`,
//! Python's `csv.DictReader`, the `csv` crate's default reader) gets the columns. The fields of
//! the binary header that the columns cannot carry (plant, parameters, number of actions,
//! metadata, whether the last episode is still open) go in a sidecar file next to it, `NAME.meta`
//! for `NAME` (`transitions.csv.meta` for `transitions.csv`), one field a line, tab-separated
//! (`⇥` below), with `\\`, `\t`, `\n`, `\r` escaped:
//!
//! ```text
//! # fqi-transitions csv ⇥ 1
//! # plant ⇥ mountain-car
//! # plant_param ⇥ dt ⇥ 0.05
//! # n_actions ⇥ 3
//! # metadata ⇥ seed ⇥ 42
//! # last_episode ⇥ open
//! ```
//!
//! The older layout, with these lines before the column row of the CSV itself, is still read.
//! All of them are optional on import: without them (no sidecar) the plant is unknown (empty),
//! the number of actions is the largest action index plus one, and the last episode is truncated.
//! `#` lines of other kinds are comments and are ignored. Floats are printed with Rust's `{}`, the
//! shortest decimal that parses back to the same `f64`, so export and import of the pair are
//! bit-exact.

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::fmt::Write as _;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::file::{io_at, write_atomic};
use crate::set::TransitionSet;
use crate::status::Status;

const FORMAT_LINE: &str = "fqi-transitions csv";

/// An [`Error::Csv`] at `line` (`-` for `column` when the whole record is at fault).
fn csv_err(line: u64, column: &str, message: String) -> Error {
    Error::Csv {
        line,
        column: column.to_owned(),
        message,
    }
}

fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '\t' => out.push_str("\\t"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            c => out.push(c),
        }
    }
    out
}

fn unescape(s: &str, line: u64) -> Result<String> {
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        match chars.next() {
            Some('\\') => out.push('\\'),
            Some('t') => out.push('\t'),
            Some('n') => out.push('\n'),
            Some('r') => out.push('\r'),
            other => {
                let other = other.map(String::from).unwrap_or_default();
                let message =
                    format!("an escape should be one of \\\\ \\t \\n \\r, but is \\{other}");
                return Err(csv_err(line, "-", message));
            }
        }
    }
    Ok(out)
}

/// The CSV header for state dimension `d`.
pub(crate) fn csv_columns(d: usize) -> Vec<String> {
    let mut names = vec!["episode".to_owned(), "step".to_owned()];
    names.extend((0..d).map(|j| format!("s{j}")));
    names.push("action".to_owned());
    names.push("reward".to_owned());
    names.extend((0..d).map(|j| format!("ns{j}")));
    names.push("status".to_owned());
    names
}

fn csv_error(e: &csv::Error, line_offset: u64) -> Error {
    let line = e.position().map_or(0, |p| p.line()) + line_offset;
    csv_err(line, "-", e.to_string())
}

/// Header fields read from `#` lines.
#[derive(Default)]
struct Preamble {
    plant: Option<String>,
    plant_params: BTreeMap<String, f64>,
    n_actions: Option<usize>,
    metadata: BTreeMap<String, String>,
    last_open: bool,
}

fn parse_preamble_line(p: &mut Preamble, text: &str, line: u64) -> Result<()> {
    let bad = |message| csv_err(line, "-", message);
    let body = text
        .strip_prefix('#')
        .unwrap_or(text)
        .trim_start_matches(' ');
    let fields: Vec<&str> = body.split('\t').collect();
    match fields.as_slice() {
        [kind, version] if *kind == FORMAT_LINE && *version != "1" => {
            return Err(bad(format!(
                "the csv format version should be 1, but is {version}"
            )));
        }
        ["plant", name] => p.plant = Some(unescape(name, line)?),
        ["plant_param", name, value] => {
            let v: f64 = value.parse().map_err(|_| {
                bad(format!(
                    "plant parameter {name} should be a number, but is `{value}`"
                ))
            })?;
            p.plant_params.insert(unescape(name, line)?, v);
        }
        ["n_actions", value] => {
            let message = format!("n_actions should be a positive integer, but is `{value}`");
            p.n_actions = Some(value.parse().map_err(|_| bad(message))?);
        }
        ["metadata", key, value] => {
            p.metadata
                .insert(unescape(key, line)?, unescape(value, line)?);
        }
        ["last_episode", value] => match *value {
            "open" => p.last_open = true,
            "closed" => p.last_open = false,
            other => {
                return Err(bad(format!(
                    "last_episode should be open or closed, but is `{other}`"
                )));
            }
        },
        // Other `#` lines are comments.
        _ => {}
    }
    Ok(())
}

/// One parsed data row.
struct Row {
    line: u64,
    episode: u64,
    step: u64,
    state: Vec<f64>,
    action: u32,
    reward: f64,
    next_state: Vec<f64>,
    status: Status,
}

/// The sidecar file that holds the metadata of the CSV file `path`: `path` with `.meta` appended
/// to its file name (`transitions.csv.meta` for `transitions.csv`).
#[must_use]
pub fn csv_meta_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(OsString::from).unwrap_or_default();
    name.push(".meta");
    path.with_file_name(name)
}

impl TransitionSet {
    /// The metadata lines of the sidecar file (see the crate docs).
    #[must_use]
    pub fn csv_meta_string(&self) -> String {
        let mut pre = String::new();
        // Writing to a String cannot fail.
        let _ = writeln!(pre, "# {FORMAT_LINE}\t1");
        let _ = writeln!(pre, "# plant\t{}", escape(self.plant()));
        for (k, v) in self.plant_params() {
            let _ = writeln!(pre, "# plant_param\t{}\t{v}", escape(k));
        }
        let _ = writeln!(pre, "# n_actions\t{}", self.n_actions());
        for (k, v) in self.metadata() {
            let _ = writeln!(pre, "# metadata\t{}\t{}", escape(k), escape(v));
        }
        if self.has_open_episode() {
            let _ = writeln!(pre, "# last_episode\topen");
        }
        pre
    }

    /// Writes the rows of the set as CSV, the column row first (see the crate docs); the fields
    /// the columns cannot carry are in [`Self::csv_meta_string`].
    ///
    /// # Errors
    /// [`Error::Csv`] if writing to `writer` fails.
    pub fn write_csv<W: Write>(&self, writer: W) -> Result<()> {
        let mut csv = csv::Writer::from_writer(writer);
        let to_err = |e: csv::Error| csv_error(&e, 0);
        csv.write_record(csv_columns(self.state_dim()))
            .map_err(to_err)?;
        let mut field = String::new();
        let mut put = |csv: &mut csv::Writer<W>, args: std::fmt::Arguments<'_>| {
            field.clear();
            let _ = field.write_fmt(args);
            csv.write_field(&field).map_err(to_err)
        };
        for (k, e) in self.episodes().iter().enumerate() {
            for (step, i) in e.range().enumerate() {
                put(&mut csv, format_args!("{k}"))?;
                put(&mut csv, format_args!("{step}"))?;
                for v in self.state(i) {
                    put(&mut csv, format_args!("{v}"))?;
                }
                put(&mut csv, format_args!("{}", self.actions()[i]))?;
                put(&mut csv, format_args!("{}", self.rewards()[i]))?;
                for v in self.next_state(i) {
                    put(&mut csv, format_args!("{v}"))?;
                }
                put(&mut csv, format_args!("{}", self.statuses()[i]))?;
                csv.write_record(None::<&[u8]>).map_err(to_err)?;
            }
        }
        csv.flush().map_err(|e| csv_err(0, "-", e.to_string()))
    }

    /// The rows of the set as CSV text, the column row first (as [`Self::write_csv`]).
    ///
    /// # Errors
    /// None in practice (writing to memory); the signature matches [`Self::write_csv`].
    pub fn to_csv_string(&self) -> Result<String> {
        let mut out = Vec::new();
        self.write_csv(&mut out)?;
        String::from_utf8(out).map_err(|e| Error::Encode {
            reason: e.to_string(),
        })
    }

    /// Saves the set as a CSV file and its sidecar [`csv_meta_path`], each atomically (as
    /// [`Self::save`]).
    ///
    /// # Errors
    /// [`Error::Io`] with the path concerned.
    pub fn save_csv(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        write_atomic(path, self.to_csv_string()?.as_bytes())?;
        write_atomic(&csv_meta_path(path), self.csv_meta_string().as_bytes())
    }

    /// Loads and validates a CSV file, with its sidecar [`csv_meta_path`] if there is one; a file
    /// in the older layout carries its metadata lines itself.
    ///
    /// # Errors
    /// [`Error::Io`] with the path if the file, or a sidecar that exists, cannot be read;
    /// otherwise as [`Self::parse_csv_with_meta`].
    pub fn load_csv(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(io_at(path))?;
        let meta_path = csv_meta_path(path);
        match std::fs::read_to_string(&meta_path) {
            Ok(meta) => Self::parse_csv_with_meta(&text, &meta),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Self::parse_csv(&text),
            Err(source) => Err(io_at(&meta_path)(source)),
        }
    }

    /// Reads and validates CSV text, without a sidecar: in the older layout (metadata lines
    /// before the column row) it is complete, otherwise the defaults of the crate docs apply.
    ///
    /// # Errors
    /// [`Error::Csv`] (line and column) for a malformed field, a bad `#` line, episode and step
    /// numbers that do not count up, NaN or infinity, an action out of range and the other
    /// validation errors of [`Self::push`] (every error of a row is told by the file's line,
    /// 1-based, `#` lines and the column row included); [`Error::CsvHeader`] for a header without
    /// the format's columns.
    pub fn read_csv<R: Read>(mut reader: R) -> Result<Self> {
        let mut text = String::new();
        reader
            .read_to_string(&mut text)
            .map_err(|e| csv_err(0, "-", format!("cannot read the text: {e}")))?;
        Self::parse_csv(&text)
    }

    /// Parses and validates CSV text with the text of its sidecar (as
    /// [`Self::csv_meta_string`] writes it): the inverse of [`Self::to_csv_string`] and
    /// [`Self::csv_meta_string`] together.
    ///
    /// # Errors
    /// As [`Self::read_csv`]; an error in the sidecar is an [`Error::Csv`] with the sidecar's
    /// line and column `metadata`.
    pub fn parse_csv_with_meta(text: &str, meta: &str) -> Result<Self> {
        let mut pre = Preamble::default();
        for (i, line) in meta.lines().enumerate() {
            let line_no = i as u64 + 1;
            parse_preamble_line(&mut pre, line.trim_end_matches('\r'), line_no).map_err(
                |e| match e {
                    Error::Csv { line, message, .. } => csv_err(line, "metadata", message),
                    other => other,
                },
            )?;
        }
        parse_with(pre, text)
    }

    /// Parses and validates CSV text (as [`Self::read_csv`]).
    ///
    /// # Errors
    /// As [`Self::read_csv`].
    pub fn parse_csv(text: &str) -> Result<Self> {
        parse_with(Preamble::default(), text)
    }
}

/// Parses `text`, its own leading `#` lines (the older layout) added to `pre`.
fn parse_with(mut pre: Preamble, text: &str) -> Result<TransitionSet> {
    let mut rest = text;
    let mut comment_lines = 0u64;
    while rest.starts_with('#') {
        let (line, tail) = rest.split_once('\n').unwrap_or((rest, ""));
        comment_lines += 1;
        parse_preamble_line(&mut pre, line.trim_end_matches('\r'), comment_lines)?;
        rest = tail;
    }
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(rest.as_bytes());
    let header = csv
        .headers()
        .map_err(|e| csv_error(&e, comment_lines))?
        .clone();
    let found: Vec<&str> = header.iter().collect();
    let shape = "episode,step,s0..s{d-1},action,reward,ns0..ns{d-1},status";
    if found.len() < 7 || found.len().is_multiple_of(2) {
        return Err(Error::CsvHeader {
            expected: shape.to_owned(),
            found: found.join(","),
        });
    }
    let d = (found.len() - 5) / 2;
    let expected = csv_columns(d);
    if found != expected {
        return Err(Error::CsvHeader {
            expected: expected.join(","),
            found: found.join(","),
        });
    }
    let mut rows = Vec::new();
    let mut record = csv::StringRecord::new();
    while csv
        .read_record(&mut record)
        .map_err(|e| csv_error(&e, comment_lines))?
    {
        let line = record.position().map_or(0, |p| p.line()) + comment_lines;
        rows.push(parse_row(&record, &expected, d, line)?);
    }
    let n_actions = pre.n_actions.unwrap_or_else(|| {
        rows.iter()
            .map(|r| r.action as usize + 1)
            .max()
            .unwrap_or(1)
    });
    let mut set = TransitionSet::new(d, n_actions)?;
    set.set_plant(&pre.plant.unwrap_or_default(), pre.plant_params)?;
    *set.metadata_mut() = pre.metadata;
    let mut previous: Option<(u64, u64)> = None;
    for row in &rows {
        let bad = |column: &str, message| csv_err(row.line, column, message);
        match previous {
            None if row.episode != 0 || row.step != 0 => {
                return Err(bad(
                    "episode",
                    format!(
                        "the first row should be episode 0, step 0, but is episode {}, step {}",
                        row.episode, row.step
                    ),
                ));
            }
            None => {}
            Some((episode, step)) if row.episode == episode => {
                if row.step != step + 1 {
                    return Err(bad(
                        "step",
                        format!("step should be {}, but is {}", step + 1, row.step),
                    ));
                }
                if !set.has_open_episode() {
                    return Err(bad(
                        "episode",
                        format!("episode {episode} goes on after a terminal status"),
                    ));
                }
            }
            Some((episode, _)) if row.episode == episode + 1 => {
                if row.step != 0 {
                    return Err(bad(
                        "step",
                        format!(
                            "a new episode should start at step 0, but starts at {}",
                            row.step
                        ),
                    ));
                }
                if set.has_open_episode() {
                    set.end_episode()?;
                }
            }
            Some((episode, _)) => {
                return Err(bad(
                    "episode",
                    format!(
                        "episode should be {episode} or {}, but is {}",
                        episode + 1,
                        row.episode
                    ),
                ));
            }
        }
        // The set numbers its transitions; a CSV reader counts lines, as every other error of
        // this parser does: the set's errors are told by line.
        set.push(
            &row.state,
            row.action,
            row.reward,
            &row.next_state,
            row.status,
        )
        .map_err(|e| match e {
            Error::NonFinite { column, value, .. } => bad(
                &column,
                format!("every value should be finite, but this one is {value}"),
            ),
            Error::ActionOutOfRange {
                action, n_actions, ..
            } => bad(
                "action",
                format!("action should be in [0, {n_actions}), but is {action}"),
            ),
            other => bad("-", other.to_string()),
        })?;
        previous = Some((row.episode, row.step));
    }
    if set.has_open_episode() && !pre.last_open {
        set.end_episode()?;
    }
    Ok(set)
}

fn parse_row(record: &csv::StringRecord, names: &[String], d: usize, line: u64) -> Result<Row> {
    let field = |j: usize| record.get(j).unwrap_or("");
    let bad = |j: usize, what: &str| {
        let message = format!("{} should be {what}, but is `{}`", names[j], field(j));
        csv_err(line, &names[j], message)
    };
    let int = |j: usize| {
        field(j)
            .parse::<u64>()
            .map_err(|_| bad(j, "a non-negative integer"))
    };
    let float = |j: usize| field(j).parse::<f64>().map_err(|_| bad(j, "a number"));
    let action_col = 2 + d;
    let status_col = 4 + 2 * d;
    Ok(Row {
        line,
        episode: int(0)?,
        step: int(1)?,
        state: (2..2 + d).map(float).collect::<Result<_>>()?,
        action: field(action_col).parse::<u32>().map_err(|_| {
            bad(
                action_col,
                "an action index (a non-negative 32-bit integer)",
            )
        })?,
        reward: float(action_col + 1)?,
        next_state: (action_col + 2..status_col)
            .map(float)
            .collect::<Result<_>>()?,
        status: Status::from_name(field(status_col))
            .ok_or_else(|| bad(status_col, "continuing, goal or failure"))?,
    })
}
