//! The CSV of recorded tip twists a scene's `input.kind = "csv"` names: header
//! `t_s,vx,vy,vz,wx,wy,wz`, time increasing, every value finite; comments and blank lines
//! skipped. A fault names the file, the line and the column.

use nalgebra::Vector6;

use super::SceneError;
use crate::run::input::{RecordedTwists, CSV_COLUMNS};

/// Reads recorded twists from the CSV text of `file`; every fault names the file, line and
/// column.
pub(super) fn read_twists(file: &str, text: &str) -> Result<RecordedTwists, SceneError> {
    let err = |line: usize, col: Option<&str>, msg: String| {
        let e = SceneError::new(file, msg).at_line(Some(line));
        match col {
            Some(c) => e.key(format!("column {c}")),
            None => e,
        }
    };
    let mut lines = text.lines().enumerate();
    let header = loop {
        match lines.next() {
            Some((_, l)) if l.trim().is_empty() || l.trim_start().starts_with('#') => {}
            Some((i, l)) => break (i + 1, l),
            None => {
                return Err(SceneError::new(file, "empty file: expected a header").at_line(Some(1)))
            }
        }
    };
    let names: Vec<&str> = header.1.split(',').map(str::trim).collect();
    if names != CSV_COLUMNS {
        return Err(err(
            header.0,
            None,
            format!(
                "header is \"{}\", expected \"{}\"",
                header.1.trim(),
                CSV_COLUMNS.join(",")
            ),
        ));
    }
    let (mut times_s, mut twists) = (Vec::new(), Vec::new());
    for (i, l) in lines {
        let line = i + 1;
        if l.trim().is_empty() || l.trim_start().starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = l.split(',').map(str::trim).collect();
        if cells.len() != CSV_COLUMNS.len() {
            return Err(err(
                line,
                None,
                format!("{} values, expected {}", cells.len(), CSV_COLUMNS.len()),
            ));
        }
        let mut row = [0.0; 7];
        for (k, cell) in cells.iter().enumerate() {
            let v: f64 = cell.parse().map_err(|_| {
                err(
                    line,
                    Some(CSV_COLUMNS[k]),
                    format!("\"{cell}\" is not a number"),
                )
            })?;
            if !v.is_finite() {
                return Err(err(
                    line,
                    Some(CSV_COLUMNS[k]),
                    format!("{cell} is not a finite number"),
                ));
            }
            row[k] = v;
        }
        if let Some(&last) = times_s.last() {
            if row[0] <= last {
                return Err(err(
                    line,
                    Some("t_s"),
                    format!("time {} does not increase (previous {last})", row[0]),
                ));
            }
        }
        times_s.push(row[0]);
        twists.push(Vector6::from_column_slice(&row[1..]));
    }
    if times_s.is_empty() {
        return Err(err(header.0, None, "no samples after the header".into()));
    }
    Ok(RecordedTwists::new(times_s, twists))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_csv_names_file_line_and_column() {
        let cases = [
            (
                "t_s,vx,vy,vz,wx,wy,wz\n0,0,NaN,0,0,0,0\n",
                "x.csv:2: column vy",
            ),
            (
                "t_s,vx,vy,vz,wx,wy,wz\n0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n",
                "x.csv:3: column t_s",
            ),
            (
                "t_s,vx,vy,vz,wx,wy,wz\n0,0,abc,0,0,0,0\n",
                "x.csv:2: column vy",
            ),
            ("t_s,vx,vy,vz,wx,wy,wz\n0,0,0\n", "x.csv:2: 3 values"),
            ("t,vx\n", "x.csv:1: header"),
            ("", "x.csv:1: empty"),
        ];
        for (text, want) in cases {
            let e = read_twists("x.csv", text).unwrap_err().to_string();
            assert!(e.starts_with(want), "{e:?} should start with {want:?}");
        }
    }
}
