//! The `csv` builder's file: grains read from a CSV file.

use crate::model::state::State;
use crate::util::error::SceneError;
use std::path::Path;

/// Columns a particle CSV file may have, with their units.
const CSV_COLUMNS: [(&str, &str); 10] = [
    ("x", "m"),
    ("y", "m"),
    ("z", "m"),
    ("radius", "m"),
    ("vx", "m/s"),
    ("vy", "m/s"),
    ("vz", "m/s"),
    ("wx", "rad/s"),
    ("wy", "rad/s"),
    ("wz", "rad/s"),
];

/// Largest CSV file read, bytes: 4 GiB, about sixteen times what [`crate::scene::MAX_GRAINS`]
/// grains take with all ten columns at full precision (about 250 bytes a row).
pub const MAX_CSV_BYTES: u64 = 4 << 30;

/// Longest line of a CSV file, bytes (a row of ten full-precision numbers takes about 250).
pub const MAX_CSV_LINE: usize = 4096;

/// Read grains from a CSV file with header `x,y,z,radius[,vx,vy,vz,wx,wy,wz]` (any order;
/// blank lines and lines starting with `#` are skipped), at most [`crate::scene::MAX_GRAINS`]
/// of them ([`read_csv_capped`]). Every error names the file, the line and the column.
pub fn read_csv(path: &Path, density: f64) -> Result<State, SceneError> {
    let cap = crate::scene::MAX_GRAINS;
    read_csv_capped(
        path,
        density,
        cap,
        &format!("at most {cap} grains are supported"),
    )
}

/// [`read_csv`] with at most `max_grains` grains (`why` says where the cap comes from, for the
/// message). Only a regular file of at most [`MAX_CSV_BYTES`] is read, line by line (no line
/// longer than [`MAX_CSV_LINE`]), and reading stops at the first grain beyond the cap, so no
/// file is read without bound and no state grows beyond the cap.
pub fn read_csv_capped(
    path: &Path,
    density: f64,
    max_grains: usize,
    why: &str,
) -> Result<State, SceneError> {
    use std::io::{BufRead, Read};
    let file = path.display().to_string();
    let io_err = |e: std::io::Error| SceneError::Io {
        file: file.clone(),
        message: e.to_string(),
    };
    let (f, _) = crate::util::fs::open_regular(path, MAX_CSV_BYTES, "CSV file").map_err(io_err)?;
    let csv_err = |line: usize, message: String| SceneError::Csv {
        file: file.clone(),
        line,
        message,
    };
    let mut reader = std::io::BufReader::new(f.take(MAX_CSV_BYTES + 1));
    let mut buf = Vec::new();
    let mut line_no = 0usize;
    let mut total = 0u64;
    // the next line that is neither blank nor a comment: (1-based line number, text)
    let mut next_line = || -> Result<Option<(usize, String)>, SceneError> {
        loop {
            buf.clear();
            let n = (&mut reader)
                .take(MAX_CSV_LINE as u64 + 1)
                .read_until(b'\n', &mut buf)
                .map_err(io_err)?;
            if n == 0 {
                return Ok(None);
            }
            total += n as u64;
            if total > MAX_CSV_BYTES {
                return Err(io_err(std::io::Error::other(format!(
                    "grew beyond {MAX_CSV_BYTES} bytes while it was read; a CSV file may have at most {MAX_CSV_BYTES} bytes"
                ))));
            }
            line_no += 1;
            if buf.len() > MAX_CSV_LINE {
                return Err(csv_err(
                    line_no,
                    format!("the line is longer than {MAX_CSV_LINE} bytes (a row of ten numbers takes about 250)"),
                ));
            }
            let text = std::str::from_utf8(&buf).map_err(|e| {
                csv_err(
                    line_no,
                    format!(
                        "not UTF-8 text (invalid byte at column {})",
                        e.valid_up_to() + 1
                    ),
                )
            })?;
            let t = text.trim();
            if t.is_empty() || t.starts_with('#') {
                continue;
            }
            return Ok(Some((
                line_no,
                text.trim_end_matches(['\n', '\r']).to_string(),
            )));
        }
    };
    let Some((hl, header)) = next_line()? else {
        return Err(csv_err(
            1,
            "empty file: expected a header `x,y,z,radius[,vx,vy,vz,wx,wy,wz]`".into(),
        ));
    };
    let cols: Vec<&str> = header.split(',').map(|s| s.trim()).collect();
    let allowed: Vec<&str> = CSV_COLUMNS.iter().map(|c| c.0).collect();
    for (k, c) in cols.iter().enumerate() {
        if !allowed.contains(c) {
            return Err(csv_err(
                hl,
                format!(
                    "unknown column `{c}` in header `{header}`; allowed columns: {}",
                    allowed.join(", ")
                ),
            ));
        }
        if cols[..k].contains(c) {
            return Err(csv_err(
                hl,
                format!("column `{c}` appears twice in header `{header}`"),
            ));
        }
    }
    // column index of each known field, in CSV_COLUMNS order
    let idx: Vec<Option<usize>> = allowed
        .iter()
        .map(|name| cols.iter().position(|c| c == name))
        .collect();
    for (k, name) in allowed[..4].iter().enumerate() {
        if idx[k].is_none() {
            return Err(csv_err(
                hl,
                format!("missing column `{name}` in header `{header}`; required: x, y, z, radius"),
            ));
        }
    }
    let mut st = State::default();
    while let Some((ln, line)) = next_line()? {
        if st.len() >= max_grains {
            return Err(csv_err(ln, format!("more than {max_grains} grains: {why}")));
        }
        let vals: Vec<&str> = line.split(',').map(|s| s.trim()).collect();
        if vals.len() != cols.len() {
            return Err(csv_err(
                ln,
                format!(
                    "{} values for the {} columns of the header `{header}`",
                    vals.len(),
                    cols.len()
                ),
            ));
        }
        let mut v = [0.0; 10];
        for (k, (name, unit)) in CSV_COLUMNS.iter().enumerate() {
            let Some(c) = idx[k] else { continue };
            let s = vals[c];
            let x: f64 = s.parse().map_err(|_| {
                csv_err(
                    ln,
                    format!("column `{name}` = `{s}` is not a number (expected a finite number, {unit})"),
                )
            })?;
            if !x.is_finite() {
                return Err(csv_err(
                    ln,
                    format!("column `{name}` = {x:?}: must be finite ({unit})"),
                ));
            }
            v[k] = x;
        }
        if !(v[3] > 0.0) {
            return Err(csv_err(
                ln,
                format!("column `radius` = {:?}: must be > 0 m", v[3]),
            ));
        }
        st.push(
            v[3],
            density,
            [v[0], v[1], v[2]],
            [v[4], v[5], v[6]],
            [v[7], v[8], v[9]],
        );
    }
    if st.is_empty() {
        return Err(csv_err(hl + 1, "no grains after the header".into()));
    }
    Ok(st)
}
