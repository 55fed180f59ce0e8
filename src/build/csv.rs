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

/// Read grains from a CSV file with header `x,y,z,radius[,vx,vy,vz,wx,wy,wz]` (any order;
/// blank lines and lines starting with `#` are skipped). Every error names the file, the line
/// and the column.
pub fn read_csv(path: &Path, density: f64) -> Result<State, SceneError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let csv_err = |line: usize, message: String| SceneError::Csv {
        file: file.clone(),
        line,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((hl, header)) = lines.next() else {
        return Err(csv_err(
            1,
            "empty file: expected a header `x,y,z,radius[,vx,vy,vz,wx,wy,wz]`".into(),
        ));
    };
    let hl = hl + 1;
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
    for (ln, line) in lines {
        let ln = ln + 1;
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
