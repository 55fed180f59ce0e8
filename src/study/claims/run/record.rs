//! The compact per-run records a claim commits (`report/RULES_V2.md` section 8):
//! `report/<claim>/runs_v2.jsonl`, one sealed JSON-lines file with the numbers the rules read
//! of every run and no time series, so that a claim re-decides from the repository alone after
//! its runs directory (in `target/`) is gone.
//!
//! Format: line 1 a header `{"format": "granular-drift runs_v2", "version": 1, "claim": ...,
//! "runs": n}`, then one [`RunRecord`] per line, then `{"seal": <blake3 hex of the preceding
//! lines, newlines included>}`. [`read`] refuses a file whose seal or count does not match
//! (an edited or truncated record must not decide a verdict).

use super::{DemRun, RunResult};
use crate::study::error::StudyError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The records' file name in a claim's report directory.
pub const RECORDS_FILE: &str = "runs_v2.jsonl";

/// The header's `format`.
pub const RECORDS_FORMAT: &str = "granular-drift runs_v2";

/// The header's `version`.
pub const RECORDS_VERSION: u32 = 1;

/// The structure probe's summary of an ordered run (the intact part of its window).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureFields {
    /// Time covered by intact segments inside the measured window, s.
    pub intact_time: f64,
    /// `intact_time` over the window's length.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub intact_fraction: f64,
    /// Time of the layout's break from the start of the vibration, s (censored when
    /// `never_broke`; NaN without snapshots).
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub survival_time: f64,
    /// True when the layout never broke (the survival time is a lower bound).
    pub never_broke: bool,
    /// `<V_x^CM>` over the intact part of the window, m/s (NaN without intact time).
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub intact_mean: f64,
    /// Its block standard error, m/s (NaN with fewer than two blocks).
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub intact_se: f64,
    /// The intact part's block velocities, m/s.
    pub intact_blocks: Vec<f64>,
}

/// The bottom plate's figures of a plate run (paper Fig. 3e-h).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlateFields {
    /// `gamma+`, N s/m (NaN without a sample of that sign).
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub gamma_plus: f64,
    /// `gamma-`, N s/m.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub gamma_minus: f64,
    /// The periodic cell along x, `[x_lo, x_hi]` (m): the z-mirror maps x to
    /// `x_lo + x_hi - x` (`run.mirror_x`); `None` when the scene does not validate.
    pub x_cell: Option<[f64; 2]>,
    /// Per grain that touched the plate: `[x at the window's start (wrapped, m),
    /// time-averaged |F^N| (N), time-averaged F^T_x (N), time-averaged overlap (m), fraction of
    /// samples in contact]` (the grain id of [`super::PlateStats::bottom_grains`] in
    /// [`PlateFields::ids`]).
    pub bottom: Vec<[f64; 5]>,
    /// The grain id of each entry of [`PlateFields::bottom`] (empty in records written before
    /// it was kept: a result rebuilt from such a record has no ids).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ids: Vec<u64>,
}

/// One run's record: what the v2 rules read of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The member's key (its run file's name in the runs directory: label, Gamma, seed and
    /// the hash of scene, timing and probes).
    pub key: String,
    /// Layout or packing family.
    pub label: String,
    /// Vibration `Gamma`.
    pub gamma: f64,
    /// Seed.
    pub seed: u64,
    /// Transient before the measured window, s.
    pub transient: f64,
    /// Measured window asked for, s.
    pub measure: f64,
    /// Measured window run (whole blocks), s.
    pub measured: f64,
    /// Block length used, s.
    pub block: f64,
    /// Grains.
    pub grains: usize,
    /// `<V_x^CM>` over the whole window, m/s.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub vx_mean: f64,
    /// Its block standard error, m/s.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub vx_se: f64,
    /// The block velocities, m/s.
    pub vx_blocks: Vec<f64>,
    /// Time variance of `V_x^CM`, m^2/s^2.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub vx_var: f64,
    /// Its block standard error.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub vx_var_se: f64,
    /// Wall-clock seconds of the run.
    pub wall_seconds: f64,
    /// CPU seconds of the thread that ran it (absent where not measured).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu_seconds: Option<f64>,
    /// The structure summary (ordered runs with the structure probe).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub structure: Option<StructureFields>,
    /// The plate figures (plate runs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plate: Option<PlateFields>,
    /// The per-grain displacement statistics (runs with the grain tracks: claim_fluidization's
    /// coherence and grains.csv).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grain_stats: Option<super::GrainStats>,
    /// The claim's own per-run analysis of the time series a record does not keep (its
    /// co-variations, persistent fractions, ...), in the claim's own form
    /// ([`RunResult::derived`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub derived: Option<serde_json::Value>,
}

impl RunRecord {
    /// The record of `result`, the output of `member`.
    pub fn of(member: &DemRun, result: &RunResult) -> RunRecord {
        let structure = result.structure.as_ref().map(|s| {
            let t = &s.record.track;
            StructureFields {
                intact_time: s.intact.intact_time,
                intact_fraction: s.intact.intact_fraction,
                survival_time: t.survival_time.unwrap_or(f64::NAN),
                never_broke: t.never_broke,
                intact_mean: s.intact.vx_mean,
                intact_se: s.intact.vx_se,
                intact_blocks: s.intact.blocks.clone(),
            }
        });
        let plate = result.plate.as_ref().map(|p| PlateFields {
            gamma_plus: p.gamma_plus,
            gamma_minus: p.gamma_minus,
            // the scene is validated for a plate run only (the one field that needs its cell)
            x_cell: member.scene.validate(&member.label).ok().map(|v| {
                let g = v.geom();
                [g.lo[0], g.hi[0]]
            }),
            bottom: p
                .bottom_grains
                .iter()
                .map(|g| [g[1], g[2], g[3], g[4], g[5]])
                .collect(),
            // ids are whole numbers below 2^53 stored as f64 by the probe
            ids: p.bottom_grains.iter().map(|g| g[0] as u64).collect(),
        });
        RunRecord {
            key: member.key().to_string(),
            label: result.label.clone(),
            gamma: result.gamma,
            seed: result.seed,
            transient: member.timing.transient,
            measure: member.timing.measure,
            measured: result.measured,
            block: result.block,
            grains: result.grains,
            vx_mean: result.vx_mean,
            vx_se: result.vx_se,
            vx_blocks: result.vx_blocks.clone(),
            vx_var: result.vx_var,
            vx_var_se: result.vx_var_se,
            wall_seconds: result.wall_seconds,
            cpu_seconds: result.cpu_seconds,
            structure,
            plate,
            grain_stats: result.grain_stats.clone(),
            derived: result.derived.clone(),
        }
    }

    /// The record with the claim's per-run analysis `derived` ([`RunRecord::derived`]).
    pub fn with_derived(mut self, derived: Option<serde_json::Value>) -> RunRecord {
        self.derived = derived;
        self
    }

    /// The run's result as far as the record holds it: every number the claims' rules and
    /// tables read (the whole-window drift and its blocks, the structure summary, the plate's
    /// `gamma+-` and bottom profile, the run's times), without the time series a record does not
    /// keep (the structure's snapshots, the plate's force samples, traces, spectra). The
    /// intact part's window is `[transient, transient + measured]` from the start of the
    /// vibration (the probe's, up to a step's rounding; no rule reads it). A result rebuilt
    /// from [`RunRecord::of`]'s record gives the same record again.
    pub fn to_result(&self) -> RunResult {
        use crate::observe::structure::{IntactDrift, StructureRecord, StructureTrack};
        let structure = self.structure.as_ref().map(|s| {
            let mut track = StructureTrack::new();
            track.survival_time = (!s.survival_time.is_nan()).then_some(s.survival_time);
            track.never_broke = s.never_broke;
            super::StructureSummary {
                record: StructureRecord {
                    track,
                    x_cm: Vec::new(),
                },
                intact: IntactDrift {
                    window: (self.transient, self.transient + self.measured),
                    intact_time: s.intact_time,
                    intact_fraction: s.intact_fraction,
                    vx_mean: s.intact_mean,
                    vx_se: s.intact_se,
                    blocks: s.intact_blocks.clone(),
                },
            }
        });
        let plate = self.plate.as_ref().map(|p| super::PlateStats {
            samples: Vec::new(),
            gamma_plus: p.gamma_plus,
            gamma_minus: p.gamma_minus,
            bottom_grains: p
                .bottom
                .iter()
                .enumerate()
                .map(|(i, g)| {
                    let id = p.ids.get(i).map_or(f64::NAN, |&id| id as f64);
                    [id, g[0], g[1], g[2], g[3], g[4]]
                })
                .collect(),
        });
        RunResult {
            label: self.label.clone(),
            gamma: self.gamma,
            seed: self.seed,
            grains: self.grains,
            measured: self.measured,
            block: self.block,
            vx_mean: self.vx_mean,
            vx_se: self.vx_se,
            vx_blocks: self.vx_blocks.clone(),
            vx_var: self.vx_var,
            vx_var_se: self.vx_var_se,
            structure,
            plate,
            grain_stats: self.grain_stats.clone(),
            derived: self.derived.clone(),
            wall_seconds: self.wall_seconds,
            cpu_seconds: self.cpu_seconds,
            ..RunResult::default()
        }
    }

    /// The run's drift over the intact part of its window, `(mean, se, intact time)`, when it
    /// counts by the rule of [`super::intact_estimate`] (held for `MIN_INTACT_SECONDS`, a
    /// finite mean and block error).
    pub fn intact_estimate(&self) -> Option<(f64, f64, f64)> {
        let s = self.structure.as_ref()?;
        (s.intact_time >= crate::study::claims::rules::MIN_INTACT_SECONDS - 1e-9
            && s.intact_se.is_finite()
            && s.intact_mean.is_finite())
        .then_some((s.intact_mean, s.intact_se, s.intact_time))
    }
}

#[derive(Serialize, Deserialize)]
struct Header {
    format: String,
    version: u32,
    claim: String,
    runs: usize,
}

#[derive(Serialize, Deserialize)]
struct Seal {
    seal: String,
}

/// The file's text for `records` of `claim`.
pub fn to_text(claim: &str, records: &[RunRecord]) -> Result<String, StudyError> {
    let mut text = line(&Header {
        format: RECORDS_FORMAT.into(),
        version: RECORDS_VERSION,
        claim: claim.into(),
        runs: records.len(),
    })?;
    for r in records {
        text.push_str(&line(r)?);
    }
    let seal = blake3::hash(text.as_bytes()).to_hex().to_string();
    text.push_str(&line(&Seal { seal })?);
    Ok(text)
}

/// Write `records` of `claim` to `path` (atomically).
pub fn write(path: &Path, claim: &str, records: &[RunRecord]) -> Result<(), StudyError> {
    let text = to_text(claim, records)?;
    crate::util::fs::write_atomic(path, text.as_bytes())
        .map_err(|e| StudyError::Claim(format!("{}: {e}", path.display())))
}

/// The records of `claim` in `path`: `None` when the file is absent; an error naming the file
/// when it is not a records file of `claim`, its seal does not match its lines, or its count
/// does not match its header.
pub fn read(path: &Path, claim: &str) -> Result<Option<Vec<RunRecord>>, StudyError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => {
            return Err(StudyError::Claim(format!(
                "{}: cannot be read as a records file ({e})",
                path.display()
            )))
        }
    };
    from_text(&text, claim)
        .map(Some)
        .map_err(|why| StudyError::Claim(format!("{}: {why}", path.display())))
}

/// The records of `claim` in `path` of the members with keys `keys`, in that order: `None`
/// when the file is absent or lacks one of them (the caller says which runs are missing), an
/// error when the file is unreadable or not a sealed records file of `claim` ([`read`]).
pub fn records_of(
    path: &Path,
    claim: &str,
    keys: &[String],
) -> Result<Option<Vec<RunRecord>>, StudyError> {
    let Some(records) = read(path, claim)? else {
        return Ok(None);
    };
    let mut by_key: std::collections::HashMap<String, RunRecord> =
        records.into_iter().map(|r| (r.key.clone(), r)).collect();
    Ok(keys.iter().map(|k| by_key.remove(k)).collect())
}

/// Claims that run another claim's sweep, with that claim: `claim_symmetry` decides on
/// `claim_mirror`'s ordered sweep, whose records file holds every one of its runs (and the
/// exact mirror pairs besides), so its records are committed once, in `claim_mirror`'s file
/// ([`write_claim`]; read back by [`read_claim`] and [`records_of_claim`]).
pub const SHARED_RECORDS: [(&str, &str); 1] = [("claim_symmetry", "claim_mirror")];

/// The claim whose records file `claim` shares ([`SHARED_RECORDS`]).
pub fn shared_with(claim: &str) -> Option<&'static str> {
    SHARED_RECORDS
        .iter()
        .find(|(c, _)| *c == claim)
        .map(|(_, o)| *o)
}

/// The records of `claim` under the report root `root`: its own file, else (absent) the file
/// of the claim it shares ([`shared_with`]), which may hold other runs too. Errors as [`read`].
pub fn read_claim(root: &Path, claim: &str) -> Result<Option<Vec<RunRecord>>, StudyError> {
    if let Some(r) = read(&root.join(claim).join(RECORDS_FILE), claim)? {
        return Ok(Some(r));
    }
    match shared_with(claim) {
        Some(o) => read(&root.join(o).join(RECORDS_FILE), o),
        None => Ok(None),
    }
}

/// [`records_of`] for `claim` under the report root `root`: from its own file, else (absent, or
/// lacking a key) from the file it shares; with the path the records came from.
pub fn records_of_claim(
    root: &Path,
    claim: &str,
    keys: &[String],
) -> Result<Option<(Vec<RunRecord>, std::path::PathBuf)>, StudyError> {
    let own = root.join(claim).join(RECORDS_FILE);
    if let Some(r) = records_of(&own, claim, keys)? {
        return Ok(Some((r, own)));
    }
    let Some(o) = shared_with(claim) else {
        return Ok(None);
    };
    let other = root.join(o).join(RECORDS_FILE);
    Ok(records_of(&other, o, keys)?.map(|r| (r, other)))
}

/// Write `claim`'s records under the report root `root` (`<root>/<claim>/runs_v2.jsonl`),
/// unless `claim` shares another claim's records and that claim's file there already holds
/// every one of them, equal to the bit: then its own file is removed (the records are
/// committed once). Returns the file that holds them.
pub fn write_claim(
    root: &Path,
    claim: &str,
    records: &[RunRecord],
) -> Result<std::path::PathBuf, StudyError> {
    let own = root.join(claim).join(RECORDS_FILE);
    if let Some(o) = shared_with(claim) {
        let other = root.join(o).join(RECORDS_FILE);
        let keys: Vec<String> = records.iter().map(|r| r.key.clone()).collect();
        // compared as their lines in the file (NaN fields, such as the survival time of a
        // layout that never broke, are unequal to themselves as numbers)
        let same = match records_of(&other, o, &keys)? {
            Some(held) => {
                let text = |rs: &[RunRecord]| -> Result<Vec<String>, StudyError> {
                    rs.iter().map(line).collect()
                };
                text(&held)? == text(records)?
            }
            None => false,
        };
        if same {
            match std::fs::remove_file(&own) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(StudyError::io("remove", &own, e)),
            }
            return Ok(other);
        }
    }
    write(&own, claim, records)?;
    Ok(own)
}

/// The records of `claim` in `text` (see [`read`]); the error says what is wrong.
pub fn from_text(text: &str, claim: &str) -> Result<Vec<RunRecord>, String> {
    let body_end = text
        .trim_end_matches('\n')
        .rfind('\n')
        .map(|i| i + 1)
        .ok_or("not a records file: fewer than two lines")?;
    let (body, last) = text.split_at(body_end);
    let seal: Seal = serde_json::from_str(last.trim_end())
        .map_err(|e| format!("the last line is not the seal ({e})"))?;
    let actual = blake3::hash(body.as_bytes()).to_hex().to_string();
    if seal.seal != actual {
        return Err(format!(
            "seal {} does not match the lines above it (blake3 {actual}): the file was edited \
             or truncated",
            seal.seal
        ));
    }
    let mut lines = body.lines();
    let header: Header = lines
        .next()
        .ok_or("no header")
        .and_then(|l| serde_json::from_str(l).map_err(|_| "line 1 is not a header"))
        .map_err(String::from)?;
    if header.format != RECORDS_FORMAT || header.version != RECORDS_VERSION {
        return Err(format!(
            "format {:?} version {} (expected {RECORDS_FORMAT:?} version {RECORDS_VERSION})",
            header.format, header.version
        ));
    }
    if header.claim != claim {
        return Err(format!("records of {:?}, expected {claim:?}", header.claim));
    }
    let mut out = Vec::new();
    for (i, l) in lines.enumerate() {
        out.push(
            serde_json::from_str::<RunRecord>(l)
                .map_err(|e| format!("line {}: not a run record ({e})", i + 2))?,
        );
    }
    if out.len() != header.runs {
        return Err(format!(
            "{} records, the header says {}",
            out.len(),
            header.runs
        ));
    }
    Ok(out)
}

/// `v` as one JSON line.
fn line<T: Serialize>(v: &T) -> Result<String, StudyError> {
    let mut s = serde_json::to_string(v)
        .map_err(|e| StudyError::Claim(format!("a run record as JSON: {e}")))?;
    s.push('\n');
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(seed: u64, intact: Option<f64>) -> RunRecord {
        RunRecord {
            key: format!("bl-G0.7-s{seed}-0123456789ab"),
            label: "bl".into(),
            gamma: 0.7,
            seed,
            transient: 1.0,
            measure: 20.0,
            measured: 20.007,
            block: 1.00035,
            grains: 61,
            vx_mean: 1.25e-5,
            vx_se: 3.0e-7,
            vx_blocks: vec![1.0e-5, 1.5e-5],
            vx_var: 2.0e-9,
            vx_var_se: 1.0e-10,
            wall_seconds: 9.5,
            cpu_seconds: Some(9.4),
            structure: intact.map(|t| StructureFields {
                intact_time: t,
                intact_fraction: t / 20.0,
                survival_time: f64::NAN,
                never_broke: true,
                intact_mean: if t > 0.0 { 1.0e-5 } else { f64::NAN },
                intact_se: if t > 0.0 { 2.0e-7 } else { f64::NAN },
                intact_blocks: vec![],
            }),
            plate: None,
            grain_stats: None,
            derived: None,
        }
    }

    #[test]
    fn a_claim_sharing_anothers_records_writes_none_while_that_file_holds_them() {
        let root = std::env::temp_dir().join(format!("gd-shared-records-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        for c in ["claim_mirror", "claim_symmetry"] {
            std::fs::create_dir_all(root.join(c)).unwrap();
        }
        let mirror = root.join("claim_mirror").join(RECORDS_FILE);
        let own = root.join("claim_symmetry").join(RECORDS_FILE);
        // NaN survival times: equal as lines, not as numbers
        let recs = vec![rec(1, Some(20.0)), rec(2, Some(0.0))];
        write(&mirror, "claim_mirror", &recs).unwrap();
        assert_eq!(
            write_claim(&root, "claim_symmetry", &recs[..1]).unwrap(),
            mirror
        );
        assert!(!own.exists());
        assert_eq!(
            read_claim(&root, "claim_symmetry").unwrap().unwrap().len(),
            2
        );
        // another run's numbers: its own file, read first
        let mut other = recs[..1].to_vec();
        other[0].vx_mean += 1e-6;
        assert_eq!(write_claim(&root, "claim_symmetry", &other).unwrap(), own);
        let back = read_claim(&root, "claim_symmetry").unwrap().unwrap();
        assert_eq!((back.len(), back[0].vx_mean), (1, other[0].vx_mean));
        // a key its own file lacks comes from the shared file, which names itself
        let (r, from) = records_of_claim(&root, "claim_symmetry", &[recs[1].key.clone()])
            .unwrap()
            .unwrap();
        assert_eq!((r.len(), from), (1, mirror.clone()));
        assert!(records_of_claim(&root, "claim_symmetry", &["nope".into()])
            .unwrap()
            .is_none());
        // a claim that shares nothing always writes its own file
        std::fs::create_dir_all(root.join("claim_cubic")).unwrap();
        let p = write_claim(&root, "claim_cubic", &recs).unwrap();
        assert_eq!(p, root.join("claim_cubic").join(RECORDS_FILE));
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn records_round_trip_with_nan_fields() {
        let recs = vec![rec(1, Some(20.0)), rec(2, Some(0.0)), rec(3, None)];
        let text = to_text("claim_mirror", &recs).unwrap();
        let back = from_text(&text, "claim_mirror").unwrap();
        assert_eq!(back.len(), 3);
        // NaN != NaN: compare the texts of the records read back
        assert_eq!(to_text("claim_mirror", &back).unwrap(), text);
        assert!(back[1].structure.as_ref().unwrap().intact_mean.is_nan());
        assert_eq!(back[0].intact_estimate(), Some((1.0e-5, 2.0e-7, 20.0)));
        assert_eq!(back[1].intact_estimate(), None);
        assert_eq!(back[2].intact_estimate(), None);
    }

    #[test]
    fn an_absent_file_is_none_and_an_unreadable_one_an_error() {
        let dir = std::env::temp_dir().join(format!("gd-records-unit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert!(read(&dir.join("absent.jsonl"), "claim_mirror")
            .unwrap()
            .is_none());
        // a directory where the file should be: not absent, refused with its path
        let err = read(&dir, "claim_mirror").unwrap_err().to_string();
        assert!(err.contains(&dir.display().to_string()), "{err}");
        // a NaN error (a run with one block) is written as null and read back
        let mut r = rec(1, Some(20.0));
        r.vx_se = f64::NAN;
        let text = to_text("claim_mirror", &[r]).unwrap();
        assert!(from_text(&text, "claim_mirror").unwrap()[0].vx_se.is_nan());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_edited_truncated_or_foreign_file_is_refused() {
        let recs = vec![rec(1, Some(20.0)), rec(2, Some(5.0))];
        let text = to_text("claim_mirror", &recs).unwrap();
        let edited = text.replacen("\"seed\":1,", "\"seed\":7,", 1);
        assert_ne!(edited, text);
        assert!(from_text(&edited, "claim_mirror")
            .unwrap_err()
            .contains("seal"));
        let mut lines: Vec<&str> = text.lines().collect();
        lines.remove(2);
        let cut = lines.join("\n") + "\n";
        assert!(from_text(&cut, "claim_mirror")
            .unwrap_err()
            .contains("seal"));
        assert!(from_text(&text, "claim_symmetry")
            .unwrap_err()
            .contains("expected \"claim_symmetry\""));
        // a resealed file whose count does not match its header
        let body: String = text.lines().take(2).map(|l| format!("{l}\n")).collect();
        let seal = blake3::hash(body.as_bytes()).to_hex().to_string();
        let short = format!("{body}{{\"seal\":\"{seal}\"}}\n");
        assert!(from_text(&short, "claim_mirror")
            .unwrap_err()
            .contains("1 records, the header says 2"));
    }
}
