//! Markdown for the generated READMEs: tables with one header row, and cell escaping.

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

#[cfg(test)]
mod tests {
    use super::*;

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
