//! Verdicts, sweeps and the claims: everything that turns runs into the paper's answers.

pub mod claims;
pub mod error;
pub mod experiment;
pub mod packings;
pub mod report;
pub mod sweep;
