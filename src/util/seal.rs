//! Sealed files: stored results and checkpoints that carry their key, the crate version and a
//! blake3 checksum of their content, checked when they are read back.
//!
//! Two forms share the rule "the checksum covers the format tag, the key, the version and the
//! content, byte for byte":
//!
//! * [`seal_json`] / [`open_json`]: a JSON envelope (still a valid, readable JSON document)
//!   ```text
//!   {
//!     "sealed": "granular-drift sealed json 1",
//!     "key": "<key>",
//!     "crate_version": "0.1.0",
//!     "blake3": "<64 hex digits>",
//!     "content": <the content's JSON text, verbatim>
//!   }
//!   ```
//! * [`seal_bytes`] / [`open_bytes`]: a binary frame `MAGIC (8 bytes) | u32 key length | key |
//!   u32 version length | version | blake3 (32 bytes) | u64 content length | content`, all
//!   integers little-endian; the file must end exactly after the content.
//!
//! A file that does not open is never used: [`SealError`] says what is wrong (not sealed,
//! truncated, checksum mismatch, another key).

use serde::Deserialize;
use serde_json::value::RawValue;

/// Format tag of the JSON envelope (part of the checksummed bytes).
pub const JSON_FORMAT: &str = "granular-drift sealed json 1";

/// First eight bytes of a sealed binary file.
pub const MAGIC: [u8; 8] = *b"GDSEAL\x00\x01";

/// Why a sealed file cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SealError {
    /// The file is not in a sealed format at all (an older, unchecked file, or something else).
    #[error("not a sealed file ({0}); it cannot be checked")]
    NotSealed(String),
    /// The file is sealed but its structure is broken (cut short, extended, bad JSON).
    #[error("damaged: {0}")]
    Damaged(String),
    /// The checksum does not match the content.
    #[error("damaged: checksum mismatch (stored {stored}, content gives {actual})")]
    Checksum {
        /// The checksum written in the file (hex, shortened).
        stored: String,
        /// The checksum of the content as read (hex, shortened).
        actual: String,
    },
    /// The file is intact but belongs to another key.
    #[error("holds the content of `{found}`, not of `{expected}`")]
    WrongKey {
        /// The key looked for.
        expected: String,
        /// The key in the file.
        found: String,
    },
}

/// What an opened sealed file holds besides its content.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Seal {
    /// The key the file was written for.
    pub key: String,
    /// The crate version that wrote it.
    pub crate_version: String,
}

fn crate_version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

fn digest(format: &[u8], key: &str, version: &str, content: &[u8]) -> blake3::Hash {
    let mut h = blake3::Hasher::new();
    for part in [format, key.as_bytes(), version.as_bytes(), content] {
        h.update(&(part.len() as u64).to_le_bytes());
        h.update(part);
    }
    h.finalize()
}

fn short(h: &str) -> String {
    h.chars().take(16).collect()
}

/// Seal the JSON text `content` (any valid JSON value) under `key`: the envelope's text, ending
/// in a newline.
pub fn seal_json(key: &str, content: &str) -> String {
    let hash = digest(
        JSON_FORMAT.as_bytes(),
        key,
        crate_version(),
        content.as_bytes(),
    );
    let q = |s: &str| serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into());
    format!(
        "{{\n  \"sealed\": {},\n  \"key\": {},\n  \"crate_version\": {},\n  \"blake3\": \"{}\",\n  \"content\": {}\n}}\n",
        q(JSON_FORMAT),
        q(key),
        q(crate_version()),
        hash.to_hex(),
        content
    )
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Envelope<'a> {
    sealed: String,
    key: String,
    crate_version: String,
    blake3: String,
    #[serde(borrow)]
    content: &'a RawValue,
}

/// Open a sealed JSON text written for `key`: the content's JSON text (checked) and the seal.
pub fn open_json<'a>(text: &'a str, key: &str) -> Result<(&'a str, Seal), SealError> {
    // the envelope ends exactly as written: a cut (even of the last newline) or anything
    // appended is damage, not a harmless variant
    let ends = text.ends_with("\n}\n");
    let probe: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| SealError::Damaged(format!("not valid JSON: {e}")))?;
    if probe.get("sealed").is_none() {
        return Err(SealError::NotSealed(
            "no `sealed` field: written before stored results carried a checksum".into(),
        ));
    }
    if !ends {
        return Err(SealError::Damaged(
            "the envelope does not end as written (cut short or extended)".into(),
        ));
    }
    let env: Envelope<'a> =
        serde_json::from_str(text).map_err(|e| SealError::Damaged(format!("bad envelope: {e}")))?;
    if env.sealed != JSON_FORMAT {
        return Err(SealError::Damaged(format!(
            "unknown format `{}` (this build reads `{JSON_FORMAT}`)",
            env.sealed
        )));
    }
    let content = env.content.get();
    let actual = digest(
        env.sealed.as_bytes(),
        &env.key,
        &env.crate_version,
        content.as_bytes(),
    )
    .to_hex()
    .to_string();
    if actual != env.blake3 {
        return Err(SealError::Checksum {
            stored: short(&env.blake3),
            actual: short(&actual),
        });
    }
    if env.key != key {
        return Err(SealError::WrongKey {
            expected: key.to_string(),
            found: env.key,
        });
    }
    Ok((
        content,
        Seal {
            key: env.key,
            crate_version: env.crate_version,
        },
    ))
}

/// Seal `content` under `key` as a binary frame.
pub fn seal_bytes(key: &str, content: &[u8]) -> Vec<u8> {
    let v = crate_version();
    let hash = digest(&MAGIC, key, v, content);
    let mut out = Vec::with_capacity(content.len() + key.len() + v.len() + 64);
    out.extend_from_slice(&MAGIC);
    for s in [key, v] {
        out.extend_from_slice(&(s.len() as u32).to_le_bytes());
        out.extend_from_slice(s.as_bytes());
    }
    out.extend_from_slice(hash.as_bytes());
    out.extend_from_slice(&(content.len() as u64).to_le_bytes());
    out.extend_from_slice(content);
    out
}

/// Open a sealed binary frame: its content (checked) and seal. The key is returned, not
/// compared: a checkpoint's key is found inside it.
pub fn open_bytes(bytes: &[u8]) -> Result<(&[u8], Seal), SealError> {
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        return Err(SealError::NotSealed(
            "no sealed-file header: written before checkpoints carried a checksum, or not a checkpoint"
                .into(),
        ));
    }
    let mut at = MAGIC.len();
    let cut = |what: &str, need: usize, at: usize| {
        SealError::Damaged(format!(
            "cut short in the {what} (needs {need} bytes at offset {at}, the file has {})",
            bytes.len()
        ))
    };
    let take = |what: &str, n: usize, at: &mut usize| -> Result<&[u8], SealError> {
        let end = at.checked_add(n).filter(|&e| e <= bytes.len());
        match end {
            Some(e) => {
                let s = &bytes[*at..e];
                *at = e;
                Ok(s)
            }
            None => Err(cut(what, n, *at)),
        }
    };
    let text = |what: &str, at: &mut usize| -> Result<String, SealError> {
        let n = u32::from_le_bytes(take(what, 4, at)?.try_into().unwrap_or([0; 4])) as usize;
        let s = take(what, n, at)?;
        String::from_utf8(s.to_vec())
            .map_err(|_| SealError::Damaged(format!("the {what} is not UTF-8")))
    };
    let key = text("key", &mut at)?;
    let version = text("crate version", &mut at)?;
    let stored = take("checksum", 32, &mut at)?.to_vec();
    let len = u64::from_le_bytes(take("length", 8, &mut at)?.try_into().unwrap_or([0; 8]));
    let rest = bytes.len() - at;
    if len != rest as u64 {
        return Err(SealError::Damaged(format!(
            "the content should be {len} bytes, the file holds {rest} after the header (cut short or extended)"
        )));
    }
    let content = &bytes[at..];
    let actual = digest(&MAGIC, &key, &version, content);
    if actual.as_bytes()[..] != stored[..] {
        let hex = |b: &[u8]| b.iter().map(|x| format!("{x:02x}")).collect::<String>();
        return Err(SealError::Checksum {
            stored: short(&hex(&stored)),
            actual: short(&actual.to_hex()),
        });
    }
    Ok((
        content,
        Seal {
            key,
            crate_version: version,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_roundtrip_and_detection() {
        let body = "{\n  \"a\": 1.5,\n  \"b\": [null, 2]\n}";
        let s = seal_json("k1", body);
        let (c, seal) = open_json(&s, "k1").expect("opens");
        assert_eq!(c, body);
        assert_eq!(seal.key, "k1");
        assert!(matches!(
            open_json(&s, "k2"),
            Err(SealError::WrongKey { .. })
        ));
        let edited = s.replace("1.5", "1.6");
        assert!(matches!(
            open_json(&edited, "k1"),
            Err(SealError::Checksum { .. })
        ));
        assert!(matches!(
            open_json(body, "k1"),
            Err(SealError::NotSealed(_))
        ));
        assert!(matches!(
            open_json(&s[..s.len() - 3], "k1"),
            Err(SealError::Damaged(_))
        ));
    }

    #[test]
    fn bytes_roundtrip_and_detection() {
        let s = seal_bytes("run-1", b"payload");
        let (c, seal) = open_bytes(&s).expect("opens");
        assert_eq!((c, seal.key.as_str()), (&b"payload"[..], "run-1"));
        for n in 0..s.len() {
            assert!(open_bytes(&s[..n]).is_err(), "truncated to {n}");
        }
        for i in 0..s.len() * 8 {
            let mut m = s.clone();
            m[i / 8] ^= 1 << (i % 8);
            assert!(open_bytes(&m).is_err(), "bit {i}");
        }
        let mut longer = s.clone();
        longer.push(0);
        assert!(open_bytes(&longer).is_err());
    }
}
