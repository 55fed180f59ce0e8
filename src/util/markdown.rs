//! Markdown for the generated READMEs: tables with one header row, cell escaping, and
//! relative links between report directories.

use std::path::{Component, Path, PathBuf};

/// One table row, `| a | b |` and a newline.
pub fn row<S: AsRef<str>>(cells: &[S]) -> String {
    let mut s = String::from("|");
    for c in cells {
        s.push(' ');
        s.push_str(c.as_ref());
        s.push_str(" |");
    }
    s.push('\n');
    s
}

/// A table: the header row, the `|---|` separator, then `rows` (each as many cells as the
/// header; cells are written as given, see [`escape_cell`]).
pub fn table<S: AsRef<str>>(header: &[&str], rows: impl IntoIterator<Item = Vec<S>>) -> String {
    let mut s = row(header);
    s.push('|');
    for _ in header {
        s.push_str("---|");
    }
    s.push('\n');
    for r in rows {
        s.push_str(&row(&r));
    }
    s
}

/// A cell's text with `|` escaped, so that it stays one cell.
pub fn escape_cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// The link from a Markdown file in `from_dir` to `target`, relative (`../claim_x/README.md`)
/// so that it resolves wherever the repository is checked out. Both paths are taken from the
/// working directory (as the report roots are); when they share no directory beyond the file
/// system's root, the target's absolute path is returned.
pub fn relative_link(from_dir: &Path, target: &Path) -> String {
    let abs = |p: &Path| -> PathBuf {
        let a = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        // `absolute` keeps `..`: fold it lexically (report paths hold no symbolic links).
        let mut out = PathBuf::new();
        for c in a.components() {
            match c {
                Component::ParentDir => {
                    out.pop();
                }
                Component::CurDir => {}
                other => out.push(other),
            }
        }
        out
    };
    let (from, to) = (abs(from_dir), abs(target));
    let f: Vec<Component> = from.components().collect();
    let t: Vec<Component> = to.components().collect();
    let common = f.iter().zip(&t).take_while(|(a, b)| a == b).count();
    if common <= 1 {
        return to.to_string_lossy().into_owned();
    }
    let mut parts: Vec<String> = vec!["..".to_string(); f.len() - common];
    parts.extend(
        t[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    parts.join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_links_climb_to_the_common_directory() {
        let l = |a: &str, b: &str| relative_link(Path::new(a), Path::new(b));
        assert_eq!(
            l("report/claim_mirror", "report/claim_robustness/README.md"),
            "../claim_robustness/README.md"
        );
        assert_eq!(
            l(
                "report/quick/claim_mirror",
                "report/claim_robustness/README.md"
            ),
            "../../claim_robustness/README.md"
        );
        assert_eq!(
            l(
                "report/readings/plate_mirror-settle/claim_mirror",
                "report/claim_robustness/README.md"
            ),
            "../../../claim_robustness/README.md"
        );
        assert_eq!(l("report/./a/../b", "report/c.md"), "../c.md");
        assert_eq!(l("/x/y", "/z/w.md"), "/z/w.md");
    }

    #[test]
    fn tables_and_escapes() {
        assert_eq!(
            table(&["a", "b"], vec![vec!["1", "2"], vec!["x", "y"]]),
            "| a | b |\n|---|---|\n| 1 | 2 |\n| x | y |\n"
        );
        assert_eq!(table::<&str>(&["a"], vec![]), "| a |\n|---|\n");
        assert_eq!(escape_cell("|v| <= 1"), "\\|v\\| <= 1");
    }
}
