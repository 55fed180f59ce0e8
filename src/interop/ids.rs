//! Unique IDs in a deck. LAMMPS (and LIGGGHTS) keep one fix, compute, region, variable or dump
//! per ID: a second `fix wall_bottom` silently replaces the first (the vibrating plate is gone
//! from the deck), a second fix of another style stops the run (`Replacing a fix, but new style
//! != old style`). Scene names are unique per kind (validation), but an ID keeps only letters,
//! digits and `_` of a name ([`sanitize`]), so two names can still meet in one ID: every deck
//! writer checks the IDs of its input script before it returns the deck ([`check_unique`]).

use crate::util::error::SceneError;

/// A name as a LAMMPS ID: every character other than an ASCII letter or digit becomes `_`.
pub fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// The commands that define an ID in their first argument (each its own namespace).
const DEFINING: [&str; 5] = ["fix", "compute", "region", "variable", "dump"];

/// Refuse a deck input script `input` (of `code`, `LAMMPS` or `LIGGGHTS`) that defines one ID
/// twice within a command's namespace. `origins` maps the IDs made from scene names to the
/// scene items they come from (`("wall_a_b", "walls[0] (`a-b`)")`), so that the message names
/// them; `file` names the scene.
pub fn check_unique(
    input: &str,
    origins: &[(String, String)],
    file: &str,
    code: &str,
) -> Result<(), SceneError> {
    // (command, id, line number)
    let mut seen: Vec<(&str, &str, usize)> = Vec::new();
    for (n, line) in input.lines().enumerate() {
        let mut t = line.split_whitespace();
        let (Some(cmd), Some(id)) = (t.next(), t.next()) else {
            continue;
        };
        if !DEFINING.contains(&cmd) {
            continue;
        }
        if let Some(&(_, _, first)) = seen.iter().find(|(c, i, _)| *c == cmd && *i == id) {
            let from: Vec<&str> = origins
                .iter()
                .filter(|(i, _)| i == id)
                .map(|(_, o)| o.as_str())
                .collect();
            let why = if from.len() >= 2 {
                format!(
                    "{} give the same ID (an ID keeps only letters, digits and `_` of a name): rename one",
                    from.join(" and ")
                )
            } else {
                "a deck writer's own IDs collide with a scene name's: rename the wall or surface"
                    .into()
            };
            return Err(SceneError::Unsupported {
                file: file.to_string(),
                message: format!(
                    "the {code} deck would define {cmd} `{id}` twice (input lines {} and {}): {why}; {code} keeps one {cmd} per ID, so the first would be lost",
                    first + 1,
                    n + 1
                ),
            });
        }
        seen.push((cmd, id, n));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_repeated_id_is_refused_with_its_lines_and_origins() {
        let input = "units si\nfix integ all nve/sphere\nfix wall_a_b all wall/gran\nregion wall_a_b block\nfix wall_a_b all wall/gran\n";
        let origins = vec![
            ("wall_a_b".to_string(), "walls[0] (`a-b`)".to_string()),
            ("wall_a_b".to_string(), "walls[1] (`a_b`)".to_string()),
        ];
        let e = check_unique(input, &origins, "s.toml", "LAMMPS")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("define fix `wall_a_b` twice (input lines 3 and 5)")
                && e.contains("walls[0] (`a-b`) and walls[1] (`a_b`) give the same ID"),
            "{e}"
        );
        // a region and a fix may share an ID (separate namespaces)
        let once = "fix wall_a_b all wall/gran\nregion wall_a_b block\n";
        assert!(check_unique(once, &origins, "s.toml", "LAMMPS").is_ok());
        assert_eq!(sanitize("a-b c"), "a_b_c");
    }
}
