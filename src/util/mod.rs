//! The bottom layer: durable files, statistics, plotting and the error types. Imports nothing
//! else of the crate.

pub mod error;
pub mod fs;
pub mod limits;
pub mod lock;
pub mod markdown;
pub mod plot;
pub mod progress;
pub mod seal;
pub mod serde_nan;
pub mod spectra;
pub mod stats;
