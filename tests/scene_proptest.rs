//! Mutated scenes never panic: the valid quasi-2D scene (and the list-built base fixture) are
//! mutated at the byte, line, key and number level, then parsed, validated and (for particle
//! lists) built. Poured scenes are not settled (that takes seconds): their particles are turned
//! into a short explicit list first, so the build path still runs.

use granular_drift::build::{build, scene_info, BuildOptions};
use granular_drift::scene::{parse_normal, GrainSpec, ParticlesSpec, Scene};
use proptest::prelude::*;
use proptest::sample::Index;

const QUASI2D: &str = include_str!("../experiments/scenes/quasi2d_random.toml");
const BASE: &str = include_str!("scenes/base.toml");

#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(Index),
    DuplicateLine(Index),
    SwapLines(Index, Index),
    DeleteByte(Index),
    InsertByte(Index, u8),
    ReplaceNumber(Index, String),
    SwapKeys(Index, Index),
    Truncate(Index),
}

/// A number as TOML writes it (nan and inf included).
fn toml_number(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{v:?}")
    }
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop::sample::select(vec![
            "0", "0.0", "-0.0", "-1", "1", "-1.0", "nan", "-nan", "inf", "-inf", "1e308",
            "-1e308", "1e-308", "5e-324", "18446744073709551615", "-9223372036854775808",
            "1e-5", "1e-4", "0.5", "0.4", "1000000",
        ])
        .prop_map(str::to_string),
        3 => (-10.0f64..10.0, -9i32..9).prop_map(|(m, e)| toml_number(m * 10f64.powi(e))),
        2 => any::<f64>().prop_map(toml_number),
        1 => any::<i64>().prop_map(|i| i.to_string()),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        2 => any::<Index>().prop_map(Mutation::DeleteLine),
        1 => any::<Index>().prop_map(Mutation::DuplicateLine),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        1 => any::<Index>().prop_map(Mutation::DeleteByte),
        1 => (
            any::<Index>(),
            prop::sample::select(b"[]{}=,\"'#\n.-+0e ".to_vec())
        )
            .prop_map(|(i, b)| Mutation::InsertByte(i, b)),
        6 => (any::<Index>(), number()).prop_map(|(i, n)| Mutation::ReplaceNumber(i, n)),
        2 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::SwapKeys(a, b)),
        1 => any::<Index>().prop_map(Mutation::Truncate),
    ]
}

/// Byte spans of the numbers of `text` (a digit, or a sign then a digit, not inside a word).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            || ((b[i] == b'-' || b[i] == b'+') && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let in_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && !in_word {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b"._+-".contains(&b[i])) {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

/// Cut `text` at a byte position, moved back to a char boundary.
fn floor_boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let join = |l: &[String]| l.join("\n") + "\n";
    match m {
        Mutation::DeleteLine(i) if !lines.is_empty() => {
            lines.remove(i.index(lines.len()));
            join(&lines)
        }
        Mutation::DuplicateLine(i) if !lines.is_empty() => {
            let k = i.index(lines.len());
            lines.insert(k, lines[k].clone());
            join(&lines)
        }
        Mutation::SwapLines(a, b) if !lines.is_empty() => {
            let n = lines.len();
            lines.swap(a.index(n), b.index(n));
            join(&lines)
        }
        Mutation::DeleteByte(i) if !text.is_empty() => {
            let k = floor_boundary(text, i.index(text.len()));
            let mut s = text.to_string();
            s.remove(k);
            s
        }
        Mutation::InsertByte(i, c) => {
            let k = floor_boundary(text, i.index(text.len() + 1));
            let mut s = text.to_string();
            s.insert(k, *c as char);
            s
        }
        Mutation::ReplaceNumber(i, v) => {
            let spans = number_spans(text);
            if spans.is_empty() {
                return text.to_string();
            }
            let (s, e) = spans[i.index(spans.len())];
            format!("{}{}{}", &text[..s], v, &text[e..])
        }
        Mutation::SwapKeys(a, b) => {
            let keyed: Vec<usize> = (0..lines.len())
                .filter(|&k| {
                    let l = lines[k].trim_start();
                    l.contains('=') && !l.starts_with('#') && !l.starts_with('[')
                })
                .collect();
            if keyed.is_empty() {
                return text.to_string();
            }
            let (ka, kb) = (keyed[a.index(keyed.len())], keyed[b.index(keyed.len())]);
            let split = |l: &str| {
                let p = l.find('=').unwrap_or(0);
                (l[..p].to_string(), l[p..].to_string())
            };
            let (key_a, rest_a) = split(&lines[ka]);
            let (key_b, rest_b) = split(&lines[kb]);
            lines[ka] = format!("{key_b}{rest_a}");
            lines[kb] = format!("{key_a}{rest_b}");
            join(&lines)
        }
        Mutation::Truncate(i) => {
            let k = floor_boundary(text, i.index(text.len() + 1));
            text[..k].to_string()
        }
        _ => text.to_string(),
    }
}

/// Replace a poured packing by a short explicit list: one grain per species radius (at most
/// six), spread along x, centred on y and resting one radius above the lowest wall along z.
fn as_short_list(scene: &mut Scene) {
    let ParticlesSpec::Poured(granular_drift::scene::PouredSpec { species, .. }) = &scene.particles
    else {
        return;
    };
    let radii: Vec<f64> = species.iter().map(|s| s.radius).take(6).collect();
    let (mut lo, mut hi) = (scene.domain.lo, scene.domain.hi);
    for w in &scene.walls {
        if let Some((a, s)) = parse_normal(&w.normal) {
            if s > 0.0 {
                lo[a] = lo[a].max(w.position);
            } else {
                hi[a] = hi[a].min(w.position);
            }
        }
    }
    let n = radii.len().max(1) as f64;
    let grains = radii
        .iter()
        .enumerate()
        .map(|(k, &r)| GrainSpec {
            radius: r,
            pos: [
                lo[0] + (k as f64 + 0.5) / n * (hi[0] - lo[0]),
                0.5 * (lo[1] + hi[1]),
                lo[2] + 1.2 * r,
            ],
            vel: [0.0; 3],
            omega: [0.0; 3],
        })
        .collect();
    scene.particles = ParticlesSpec::List(granular_drift::scene::ListSpec { grains });
}

/// Everything a user's scene goes through before a run; any panic fails the property.
/// Returns whether the scene got as far as a built simulation.
fn exercise(text: &str, force: bool) -> bool {
    let file = "mutated.toml";
    let Ok(mut scene) = Scene::from_toml_str(text, file) else {
        return false;
    };
    if let Ok(valid) = scene.validate(file) {
        let _ = scene_info(&valid, &BuildOptions::default());
        let _ = valid.hash();
        let _ = scene.hash();
    }
    as_short_list(&mut scene);
    if !matches!(scene.particles, ParticlesSpec::List { .. }) {
        return false;
    }
    let opts = BuildOptions {
        threads: 1,
        force,
        ..BuildOptions::default()
    };
    build(&scene, file, &opts).is_ok()
}

#[test]
fn unmutated_scenes_reach_the_build() {
    assert!(exercise(QUASI2D, false), "quasi2d as a short list builds");
    assert!(exercise(BASE, false), "the base fixture builds");
}

proptest! {
    // PROPTEST_CASES=N runs more cases (for a longer hunt)
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(256),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn mutated_quasi2d_never_panics(ms in prop::collection::vec(mutation(), 1..5), force in any::<bool>()) {
        let mut text = QUASI2D.to_string();
        for m in &ms {
            text = apply(&text, m);
        }
        exercise(&text, force);
    }

    #[test]
    fn mutated_list_scene_never_panics(ms in prop::collection::vec(mutation(), 1..5), force in any::<bool>()) {
        let mut text = BASE.to_string();
        for m in &ms {
            text = apply(&text, m);
        }
        exercise(&text, force);
    }
}
