//! The error type of the study layer: sweeps, the claim harness, the claims' outputs, the
//! benchmarks and the generated report. Each variant names what failed (the option, the file,
//! the sweep member) and, where there is one, the allowed range.

use crate::util::error::{RunError, SceneError};
use crate::util::fs::FsError;
use crate::util::plot::PlotError;
use std::path::PathBuf;

/// Errors of sweeps, claims, benchmarks and reports.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A command-line or configuration value is out of its allowed range; `what` names the
    /// option and its value (e.g. `--seeds 0`), `message` the range.
    #[error("{what}: {message}")]
    Invalid {
        /// The option or field, with its value where that helps.
        what: String,
        /// What is allowed.
        message: String,
    },
    /// `--shard` is not `k/n` with `0 <= k < n`.
    #[error("--shard `{value}`: expected k/n with integers 0 <= k < n, e.g. 0/4")]
    Shard {
        /// The text given.
        value: String,
    },
    /// A scene file the claim needs is missing.
    #[error(
        "{}: scene file not found (run from the repository root or pass --scenes DIR)",
        path.display()
    )]
    SceneNotFound {
        /// The path looked at.
        path: PathBuf,
    },
    /// A scene file is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A simulation failed (or a deck or checkpoint could not be written or read).
    #[error(transparent)]
    Run(#[from] RunError),
    /// An output file could not be written.
    #[error(transparent)]
    Fs(#[from] FsError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A file or directory operation failed.
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        /// What was being done (`create`, `read`, ...).
        action: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A sweep member's key is empty or not safe as a file name.
    #[error(
        "sweep member key `{key}` must be non-empty and use only letters, digits, `-`, `_`, `.`"
    )]
    MemberKey {
        /// The key.
        key: String,
    },
    /// Two members of one sweep have the same key.
    #[error("two sweep members share the key `{key}`")]
    DuplicateKey {
        /// The shared key.
        key: String,
    },
    /// A sweep member failed; `message` is the member's own error.
    #[error("sweep member `{key}`: {message}")]
    Member {
        /// The member's key.
        key: String,
        /// What went wrong.
        message: String,
    },
    /// A sweep member's result could not be serialized.
    #[error("sweep member `{key}`: {source}")]
    MemberJson {
        /// The member's key.
        key: String,
        /// The serializer's error.
        source: serde_json::Error,
    },
    /// The worker thread pool could not be built.
    #[error("thread pool: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// `--merge` found members without a result.
    #[error(
        "{}: {} of {total} sweep members have no result yet (run the missing shards first): {}{}",
        dir.display(),
        missing.len(),
        missing.iter().take(10).cloned().collect::<Vec<_>>().join(", "),
        if missing.len() > 10 { ", ..." } else { "" }
    )]
    Missing {
        /// The directory of the results.
        dir: PathBuf,
        /// Keys of the members without a result, in member order.
        missing: Vec<String>,
        /// Members of the sweep.
        total: usize,
    },
    /// `--verify` re-ran members whose results differ from the stored ones.
    #[error(
        "--verify: {} of {checked} re-run members differ from their stored results: {}",
        differ.len(),
        differ.join(", ")
    )]
    Verify {
        /// Keys of the members that differ.
        differ: Vec<String>,
        /// Members re-run.
        checked: usize,
    },
    /// A run of a claim failed; the claims' runs report their errors as text.
    #[error("{0}")]
    Claim(String),
    /// An external program (LAMMPS, a benchmark's child process) failed or gave output we
    /// cannot read.
    #[error("{program}: {message}")]
    External {
        /// The program.
        program: String,
        /// What went wrong, with the program's own words where it gave any.
        message: String,
    },
}

impl StudyError {
    /// An out-of-range option or value: `what` names it, `message` says what is allowed.
    pub fn invalid(what: impl Into<String>, message: impl Into<String>) -> Self {
        StudyError::Invalid {
            what: what.into(),
            message: message.into(),
        }
    }

    /// A failed file or directory operation on `path`.
    pub fn io(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        StudyError::Io {
            action,
            path: path.into(),
            source,
        }
    }

    /// A failure of the external program `program`.
    pub fn external(program: impl Into<String>, message: impl Into<String>) -> Self {
        StudyError::External {
            program: program.into(),
            message: message.into(),
        }
    }
}

impl From<crate::ratchet::report::ClaimError> for StudyError {
    /// The ratchet's output errors keep their kind; the others become [`StudyError::Claim`].
    fn from(e: crate::ratchet::report::ClaimError) -> Self {
        use crate::ratchet::report::ClaimError;
        match e {
            ClaimError::Fs(e) => StudyError::Fs(e),
            ClaimError::Plot(e) => StudyError::Plot(e),
            other => StudyError::Claim(other.to_string()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_what_failed() {
        let e = StudyError::Missing {
            dir: "runs".into(),
            missing: (0..12).map(|k| format!("m{k}")).collect(),
            total: 20,
        };
        assert_eq!(
            e.to_string(),
            "runs: 12 of 20 sweep members have no result yet (run the missing shards first): \
             m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, ..."
        );
        let e = StudyError::Verify {
            differ: vec!["a".into(), "b".into()],
            checked: 6,
        };
        assert_eq!(
            e.to_string(),
            "--verify: 2 of 6 re-run members differ from their stored results: a, b"
        );
        assert_eq!(
            StudyError::invalid("--seeds 0", "need at least one realization").to_string(),
            "--seeds 0: need at least one realization"
        );
    }
}
