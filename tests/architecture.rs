//! The crate's layers import in one direction only (DESIGN section 2): a module may use the
//! modules of lower layers and its own, never a higher layer nor a sibling of its own layer.
//! Read from the source text: every `crate::<module>` path outside a comment counts.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The top-level modules of `src/`, bottom layer first. Modules sharing a rank are siblings
/// and may not import each other.
const LAYERS: &[(&str, u32)] = &[
    ("util", 0),
    ("verdict", 1),
    ("model", 2),
    ("ratchet", 2),
    ("engine", 3),
    ("scene", 4),
    ("build", 5),
    ("observe", 6),
    ("run", 7),
    ("interop", 7),
    ("study", 8),
];

fn rank(m: &str) -> Option<u32> {
    LAYERS.iter().find(|l| l.0 == m).map(|l| l.1)
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("read src") {
        let p = e.expect("entry").path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The top-level module a file of `src/` belongs to (`src/run.rs` -> `run`,
/// `src/study/claims/mod.rs` -> `study`); `None` for `lib.rs`.
fn module_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?;
    let first = rel
        .components()
        .next()?
        .as_os_str()
        .to_string_lossy()
        .to_string();
    let m = first.strip_suffix(".rs").unwrap_or(&first).to_string();
    (m != "lib").then_some(m)
}

/// Every `crate::<name>` outside `//` comments, with its line number.
fn crate_refs(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let code = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            let after = &rest[i + "crate::".len()..];
            let name: String = after
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() {
                out.push((n + 1, name));
            }
            rest = after;
        }
    }
    out
}

#[test]
fn every_module_is_in_a_layer() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut unknown = Vec::new();
    for f in &files {
        if let Some(m) = module_of(&src, f) {
            if rank(&m).is_none() {
                unknown.push(m);
            }
        }
    }
    unknown.sort();
    unknown.dedup();
    assert!(
        unknown.is_empty(),
        "top-level modules without a layer in tests/architecture.rs: {unknown:?}"
    );
}

#[test]
fn imports_point_down_the_layers() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut bad: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for f in &files {
        let Some(m) = module_of(&src, f) else {
            continue;
        };
        let Some(r) = rank(&m) else { continue };
        let text = std::fs::read_to_string(f).expect("read");
        for (line, target) in crate_refs(&text) {
            if target == m {
                continue;
            }
            let Some(t) = rank(&target) else { continue };
            if t >= r {
                bad.entry(format!("{m} -> {target}"))
                    .or_default()
                    .push(format!(
                        "{}:{line}",
                        f.strip_prefix(&src).unwrap_or(f).display()
                    ));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "imports that point up or sideways through the layers: {bad:#?}"
    );
}

#[test]
fn the_scan_sees_an_upward_import() {
    // the detector itself: a `crate::study` path in a model file is reported, a comment is not
    let refs = crate_refs("use crate::study::x; // crate::run\nlet a = crate::util::fs::w;");
    assert_eq!(refs, vec![(1, "study".into()), (2, "util".into())]);
    assert!(rank("study") > rank("model"));
}
