//! Every relative link of the committed READMEs resolves (issue 30: the quick README's
//! robustness link pointed at a directory that does not exist). Read from the files: each
//! Markdown link or image `](target)` that is not a URL or an in-page anchor must name a file
//! or directory that exists, relative to the file that holds it.

use std::path::{Path, PathBuf};

fn markdown_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            // The quick default's output is ignored by git and may be stale or absent.
            if p.file_name().is_some_and(|n| n == "quick") {
                continue;
            }
            markdown_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "md") {
            out.push(p);
        }
    }
}

/// The targets of `](...)` in `text`, with their line numbers.
fn link_targets(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut rest = line;
        while let Some(at) = rest.find("](") {
            let after = &rest[at + 2..];
            let end = after.find([')', ' ']).unwrap_or(after.len());
            out.push((i + 1, after[..end].to_string()));
            rest = &after[end..];
        }
    }
    out
}

fn broken_links(files: &[PathBuf]) -> Vec<String> {
    let mut broken = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(f).expect("readable Markdown");
        for (line, target) in link_targets(&text) {
            let is_url = target.split_once(':').is_some_and(|(scheme, _)| {
                !scheme.is_empty() && scheme.chars().all(|c| c.is_ascii_alphabetic())
            });
            let path = target.split('#').next().unwrap_or("");
            if is_url || path.is_empty() {
                continue;
            }
            let resolved = f.parent().unwrap_or(Path::new(".")).join(path);
            if !resolved.exists() {
                broken.push(format!("{}:{line}: {target}", f.display()));
            }
        }
    }
    broken
}

#[test]
fn every_relative_link_in_the_committed_readmes_resolves() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("README.md")];
    markdown_files(&root.join("report"), &mut files);
    assert!(
        files.len() > 10,
        "found only {} Markdown files",
        files.len()
    );
    let broken = broken_links(&files);
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn the_link_checker_finds_a_broken_link() {
    let dir = std::env::temp_dir().join(format!("report_links_{}", std::process::id()));
    std::fs::create_dir_all(dir.join("a")).expect("temp dir");
    std::fs::write(dir.join("a/b.md"), "x").expect("write");
    let md = dir.join("a/README.md");
    std::fs::write(
        &md,
        "[ok](b.md) ![fig](b.md#x) [web](https://example.org) [anchor](#top)\n[gone](../c/README.md#y)\n",
    )
    .expect("write");
    let broken = broken_links(&[md]);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(broken.len(), 1, "{broken:?}");
    assert!(broken[0].ends_with(":2: ../c/README.md#y"), "{broken:?}");
}
