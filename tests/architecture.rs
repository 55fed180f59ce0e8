//! The crate's layers import in one direction only (DESIGN section 2): a module may use the
//! modules of lower layers and its own, never a higher layer nor a sibling of its own layer.
//! Inside `study::claims`, a claim module imports only the claims' registry (`claims/mod.rs`),
//! `run`, `harness`, `rules`, `layouts`, `study::{error, sweep}` and the layers below, never
//! another claim's module; `run`, `harness`, `rules` and `layouts` import no claim at all.
//!
//! Read from the source text (comments and string literals left out): every path that starts
//! with `crate::`, `super::` or `self::` counts, inline or in a `use`, with its `{a, b}` groups
//! expanded and `super` resolved against the file's module and the inline `mod` blocks around
//! it.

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

/// The modules of `study::claims` every claim may import (besides the registry in
/// `claims/mod.rs`); they import no claim.
const CLAIM_KIT: &[&str] = &["run", "harness", "rules", "layouts"];

/// What a claim module may import of `study` besides `study::claims`.
const STUDY_FOR_CLAIMS: &[&str] = &["error", "sweep"];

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

/// The module path of a file of `src/` (`src/run.rs` -> `[run]`, `src/study/claims/mod.rs`
/// -> `[study, claims]`, `src/study/claims/scaling/points.rs` -> `[study, claims, scaling,
/// points]`); empty for `lib.rs`.
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).expect("under src");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().to_string())
        .collect();
    let last = parts.pop().expect("a file");
    let stem = last.strip_suffix(".rs").unwrap_or(&last).to_string();
    if stem != "mod" && stem != "lib" {
        parts.push(stem);
    }
    parts
}

/// The text with comments and the contents of string and char literals blanked (kept as
/// spaces, so that positions and lines stay), raw strings included.
fn code_only(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let blank = |c: char| if c == '\n' { '\n' } else { ' ' };
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(b[i]));
                    i += 1;
                }
            }
        } else if c == 'r'
            && (next == Some('"') || next == Some('#'))
            && (i == 0 || !(b[i - 1].is_alphanumeric() || b[i - 1] == '_'))
        {
            // raw string r"..." or r#"..."#
            let mut j = i + 1;
            let mut hashes = 0;
            while j < b.len() && b[j] == '#' {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            for _ in i..=j {
                out.push(' ');
            }
            i = j + 1;
            while i < b.len() {
                if b[i] == '"' && (0..hashes).all(|k| b.get(i + 1 + k) == Some(&'#')) {
                    for _ in 0..=hashes {
                        out.push(' ');
                    }
                    i += 1 + hashes;
                    break;
                }
                out.push(blank(b[i]));
                i += 1;
            }
        } else if c == '"' {
            out.push(' ');
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < b.len() {
                    out.push(blank(b[i]));
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if c == '\''
            && ((next == Some('\\') && b.get(i + 3) == Some(&'\'')) || b.get(i + 2) == Some(&'\''))
        {
            // a char literal ('x' or '\n'); lifetimes ('a) are left alone
            let end = if next == Some('\\') { i + 3 } else { i + 2 };
            for _ in i..=end {
                out.push(' ');
            }
            i = end + 1;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Parse the use tree (or plain path) starting at `i` (just after a `::`) with the segments
/// `prefix` already read, pushing every full path it names into `out`; returns where it ends.
fn parse_tree(b: &[char], mut i: usize, prefix: Vec<String>, out: &mut Vec<Vec<String>>) -> usize {
    let skip_ws = |b: &[char], mut i: usize| {
        while i < b.len() && b[i].is_whitespace() {
            i += 1;
        }
        i
    };
    let mut path = prefix;
    loop {
        i = skip_ws(b, i);
        if i < b.len() && b[i] == '{' {
            i += 1;
            loop {
                i = skip_ws(b, i);
                if i >= b.len() {
                    return i;
                }
                if b[i] == '}' {
                    return i + 1;
                }
                if b[i] == ',' {
                    i += 1;
                    continue;
                }
                i = parse_tree(b, i, path.clone(), out);
            }
        }
        if i < b.len() && b[i] == '*' {
            out.push(path);
            return i + 1;
        }
        let start = i;
        while i < b.len() && is_ident(b[i]) {
            i += 1;
        }
        if i == start {
            out.push(path);
            return i;
        }
        path.push(b[start..i].iter().collect());
        let j = skip_ws(b, i);
        if b.get(j) == Some(&':') && b.get(j + 1) == Some(&':') {
            i = j + 2;
        } else {
            out.push(path);
            return i;
        }
    }
}

/// Every path in `text` (a file of module `file_module`) that starts with `crate`, `super` or
/// `self`, resolved to a path from the crate root, with its line number.
fn crate_refs(text: &str, file_module: &[String]) -> Vec<(usize, Vec<String>)> {
    let code = code_only(text);
    let b: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    // the inline `mod name {` blocks open at each position: (name, brace depth inside it)
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut depth = 0usize;
    let mut line = 1;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == '\n' {
            line += 1;
        }
        if c == '{' {
            depth += 1;
        }
        if c == '}' {
            if inline.last().is_some_and(|m| m.1 == depth) {
                inline.pop();
            }
            depth = depth.saturating_sub(1);
        }
        let boundary = i == 0 || !(is_ident(b[i - 1]) || b[i - 1] == ':');
        if boundary && is_ident(c) {
            let start = i;
            while i < b.len() && is_ident(b[i]) {
                i += 1;
            }
            let word: String = b[start..i].iter().collect();
            if word == "mod" {
                // `mod name {` opens an inline module
                let mut j = i;
                while j < b.len() && b[j].is_whitespace() {
                    j += 1;
                }
                let s = j;
                while j < b.len() && is_ident(b[j]) {
                    j += 1;
                }
                let name: String = b[s..j].iter().collect();
                while j < b.len() && b[j].is_whitespace() {
                    j += 1;
                }
                if !name.is_empty() && b.get(j) == Some(&'{') {
                    inline.push((name, depth + 1));
                }
                continue;
            }
            if (word == "crate" || word == "super" || word == "self")
                && b.get(i) == Some(&':')
                && b.get(i + 1) == Some(&':')
            {
                let mut here: Vec<String> = file_module.to_vec();
                here.extend(inline.iter().map(|m| m.0.clone()));
                let mut paths = Vec::new();
                let end = parse_tree(&b, i + 2, vec![word], &mut paths);
                for p in paths {
                    if let Some(abs) = resolve(&here, &p) {
                        out.push((line, abs));
                    }
                }
                for &ch in &b[i..end.min(b.len())] {
                    if ch == '\n' {
                        line += 1;
                    }
                }
                i = end;
            }
            continue;
        }
        i += 1;
    }
    out
}

/// A path relative to module `here` (`crate::`, `super::`..., `self::`) from the crate root;
/// `None` when `super` climbs above the root.
fn resolve(here: &[String], path: &[String]) -> Option<Vec<String>> {
    let mut base: Vec<String> = here.to_vec();
    let mut rest = path;
    match rest.first().map(String::as_str) {
        Some("crate") => {
            base.clear();
            rest = &rest[1..];
        }
        Some("self") => rest = &rest[1..],
        _ => {}
    }
    while rest.first().map(String::as_str) == Some("super") {
        base.pop()?;
        rest = &rest[1..];
    }
    // `self` at the end of a group (`use a::{self, b}`) names the module itself
    let mut abs = base;
    abs.extend(rest.iter().filter(|s| *s != "self").cloned());
    Some(abs)
}

/// The modules of `src/study/claims/` (a file `x.rs` or a directory `x/`).
fn claims_modules(src: &Path) -> Vec<String> {
    let mut out: Vec<String> = std::fs::read_dir(src.join("study/claims"))
        .expect("claims dir")
        .filter_map(|e| e.ok())
        .map(|e| {
            let n = e.file_name().to_string_lossy().to_string();
            n.strip_suffix(".rs").unwrap_or(&n).to_string()
        })
        .filter(|n| n != "mod")
        .collect();
    out.sort();
    out
}

/// Whether the claims module `own` (a claim or one of [`CLAIM_KIT`]) may use the path
/// `target` (from the crate root, starting with `study`), `modules` being the modules of
/// `study::claims`.
fn claim_import_allowed(own: &str, target: &[String], modules: &[String]) -> bool {
    match target.get(1).map(String::as_str) {
        Some("claims") => match target.get(2) {
            // the registry's items (`claims::CONTACTS`, `claims::Claim`)
            None => true,
            Some(t) if !modules.contains(t) => true,
            // its own module, or the kit (the kit itself may use only the kit)
            Some(t) => t == own || CLAIM_KIT.contains(&t.as_str()),
        },
        Some(x) => STUDY_FOR_CLAIMS.contains(&x),
        None => false,
    }
}

struct Source {
    rel: String,
    module: Vec<String>,
    refs: Vec<(usize, Vec<String>)>,
}

fn sources() -> Vec<Source> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    files
        .iter()
        .map(|f| {
            let module = module_path(&src, f);
            let text = std::fs::read_to_string(f).expect("read");
            Source {
                rel: f.strip_prefix(&src).unwrap_or(f).display().to_string(),
                refs: crate_refs(&text, &module),
                module,
            }
        })
        .collect()
}

#[test]
fn every_module_is_in_a_layer() {
    let mut unknown: Vec<String> = sources()
        .iter()
        .filter_map(|s| s.module.first().cloned())
        .filter(|m| rank(m).is_none())
        .collect();
    unknown.sort();
    unknown.dedup();
    assert!(
        unknown.is_empty(),
        "top-level modules without a layer in tests/architecture.rs: {unknown:?}"
    );
}

#[test]
fn imports_point_down_the_layers() {
    let mut bad: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for s in sources() {
        let Some(m) = s.module.first() else { continue };
        let Some(r) = rank(m) else { continue };
        for (line, target) in &s.refs {
            let Some(t) = target.first() else { continue };
            if t == m {
                continue;
            }
            let Some(tr) = rank(t) else { continue };
            if tr >= r {
                bad.entry(format!("{m} -> {t}"))
                    .or_default()
                    .push(format!("{}:{line}", s.rel));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "imports that point up or sideways through the layers: {bad:#?}"
    );
}

#[test]
fn a_claim_imports_the_kit_and_never_another_claim() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let modules = claims_modules(&src);
    let claims: Vec<&String> = modules
        .iter()
        .filter(|m| !CLAIM_KIT.contains(&m.as_str()))
        .collect();
    assert!(
        claims.len() >= 8,
        "the claim modules of study/claims: {claims:?}"
    );
    let mut bad: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for s in sources() {
        if s.module.len() < 3 || s.module[0] != "study" || s.module[1] != "claims" {
            continue;
        }
        let own = &s.module[2];
        for (line, target) in &s.refs {
            if target.first().map(String::as_str) != Some("study") {
                continue;
            }
            let allowed = claim_import_allowed(own, target, &modules);
            if !allowed {
                bad.entry(format!("claims::{own} -> {}", target.join("::")))
                    .or_default()
                    .push(format!("{}:{line}", s.rel));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "claim modules importing another claim (or more of study than its kit): {bad:#?}"
    );
}

#[test]
fn the_scan_sees_every_form_of_import() {
    let here = |m: &str| -> Vec<String> { m.split("::").map(String::from).collect() };
    let paths = |text: &str, m: &str| -> Vec<String> {
        crate_refs(text, &here(m))
            .into_iter()
            .map(|(l, p)| format!("{l}:{}", p.join("::")))
            .collect()
    };
    // a plain path, a comment and a string are not imports
    assert_eq!(
        paths(
            "use crate::study::x; // crate::run\nlet a = crate::util::fs::w(\"crate::run\");",
            "model"
        ),
        ["1:study::x", "2:util::fs::w"]
    );
    // groups, nested, over lines
    assert_eq!(
        paths(
            "use crate::{util::stats, study::{claims::run, error}};\nuse crate::{\n    engine,\n};",
            "model"
        ),
        [
            "1:util::stats",
            "1:study::claims::run",
            "1:study::error",
            "2:engine"
        ]
    );
    // super, super::super and self, from a file and from an inline module
    assert_eq!(
        paths(
            "use super::rules::X;\nfn f() { super::super::run::y(); self::z(); }\nmod tests {\n    use super::*;\n}",
            "study::claims::contacts"
        ),
        [
            "1:study::claims::rules::X",
            "2:study::run::y",
            "2:study::claims::contacts::z",
            "4:study::claims::contacts"
        ]
    );
    assert!(rank("study") > rank("model"));
    // the claims rule on such paths
    let modules: Vec<String> = ["contacts", "cubic", "harness", "rules", "run", "layouts"]
        .map(String::from)
        .to_vec();
    let ok = |own: &str, t: &str| claim_import_allowed(own, &here(t), &modules);
    assert!(ok("cubic", "study::claims::rules::analyse"));
    assert!(ok("cubic", "study::claims::CUBIC"));
    assert!(ok("cubic", "study::claims::cubic::block"));
    assert!(ok("cubic", "study::error::StudyError"));
    assert!(
        !ok("cubic", "study::claims::contacts::analyse"),
        "another claim"
    );
    assert!(
        !ok("harness", "study::claims::contacts"),
        "the kit uses no claim"
    );
    assert!(
        !ok("cubic", "study::report::write_report"),
        "more of study than the kit"
    );
}
