//! Error types. Every message names the file, the field (as a dotted path), the bad value and
//! the allowed range, so that a user can fix a scene without reading the source.

use std::path::PathBuf;
use thiserror::Error;

/// Errors raised while reading, validating or building a scene.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Io { file: String, message: String },

    /// TOML syntax error, or a field that is unknown, missing or of the wrong type.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },

    /// A field holds a value outside its allowed range.
    #[error("{file}: field `{field}` = {value}: {allowed}")]
    Invalid {
        file: String,
        field: String,
        value: String,
        allowed: String,
    },

    /// Two grains overlap at the start beyond the tolerance. `who` says where the two grains
    /// come from (`particles.grains[0]` at [..] m and ...).
    #[error(
        "{file}: grain ids {a} and {b} overlap at the start by {overlap:.3e} m = {fraction:.3} of \
         the smaller radius (allowed at most {tolerance}): {who}"
    )]
    Overlap {
        file: String,
        a: u32,
        b: u32,
        who: String,
        overlap: f64,
        fraction: f64,
        tolerance: f64,
    },

    /// A grain lies outside the box or behind a wall. `field` names where the coordinate comes
    /// from: the field path of a listed grain's coordinate (`particles.grains[1].pos[2]`), or a
    /// CSV data row and column.
    #[error(
        "{file}: {field} = {coord:?} m: grain id {grain} is {why}; allowed range [{lo:?}, {hi:?}] m"
    )]
    Outside {
        file: String,
        grain: u32,
        field: String,
        coord: f64,
        lo: f64,
        hi: f64,
        why: String,
    },

    /// The particle CSV file has a bad row.
    #[error("{file}:{line}: {message}")]
    Csv {
        file: String,
        line: usize,
        message: String,
    },

    /// The scene asks for something a tool cannot express.
    #[error("{file}: {message}")]
    Unsupported { file: String, message: String },
}

impl SceneError {
    pub fn invalid(
        file: &str,
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        SceneError::Invalid {
            file: file.to_string(),
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Errors raised while a simulation runs.
#[derive(Debug, Error)]
pub enum RunError {
    /// A position, velocity or force became NaN or infinite.
    #[error(
        "non-finite state: grain {grain} at step {step} (t = {time:.6e} s): {what}; \
         the last good checkpoint is kept{checkpoint}"
    )]
    NonFinite {
        grain: u32,
        step: u64,
        time: f64,
        what: String,
        checkpoint: String,
    },

    /// An overlap grew beyond the allowed fraction of a radius: the time step is too large or
    /// the scene is unphysical.
    #[error(
        "overlap too large: {who} at step {step} (t = {time:.6e} s) overlap {overlap:.3e} m = \
         {fraction:.3} of the radius (allowed {limit:.3}); the last good checkpoint is kept{checkpoint}"
    )]
    Overlap {
        who: String,
        step: u64,
        time: f64,
        overlap: f64,
        fraction: f64,
        limit: f64,
        checkpoint: String,
    },

    /// The run was interrupted (Ctrl-C); a checkpoint was written.
    #[error("interrupted at step {step}; checkpoint written to {checkpoint}")]
    Interrupted { step: u64, checkpoint: PathBuf },

    /// Building was stopped by the caller's cancel flag (Ctrl-C in the binaries) while the
    /// initial packing was poured or settled; nothing was written.
    #[error(
        "{file}: interrupted while {stage} ({done} of {total} {unit} done); nothing was written"
    )]
    BuildInterrupted {
        file: String,
        stage: &'static str,
        done: u64,
        total: u64,
        unit: &'static str,
    },

    /// I/O failure on an output file.
    #[error("{file}: {message}")]
    Io { file: String, message: String },

    /// A checkpoint could not be read or does not match this build.
    #[error("{file}: bad checkpoint: {message}")]
    Checkpoint { file: String, message: String },

    /// Scene problem discovered while building.
    #[error(transparent)]
    Scene(#[from] SceneError),

    /// An observer was set up wrongly (a zero sampling interval, a schedule that overflows).
    #[error("observer: {message}")]
    Observer { message: String },
}

impl RunError {
    /// The same error with `note` as the pointer to the last good checkpoint (errors that do
    /// not carry one are returned unchanged).
    pub fn with_checkpoint(mut self, note: String) -> Self {
        if let RunError::NonFinite { checkpoint, .. } | RunError::Overlap { checkpoint, .. } =
            &mut self
        {
            *checkpoint = note;
        }
        self
    }

    pub fn io(file: &std::path::Path, e: impl std::fmt::Display) -> Self {
        RunError::Io {
            file: file.display().to_string(),
            message: e.to_string(),
        }
    }
}
