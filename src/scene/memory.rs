//! The memory a scene needs, estimated from its grain count before anything that large is
//! allocated, and compared with the process's limit
//! ([`crate::util::limits::memory_limit`]: the machine's available memory unless a binary's
//! `--max-memory` set another). Validation checks it for the builders whose count it knows
//! (list, pour, lattice: before the lattice's state is made); the CSV builder stops reading at
//! the count the limit allows ([`grain_cap`]).

use crate::util::error::SceneError;
use crate::util::fs::human_bytes;
use crate::util::limits::{memory_limit, MemoryLimit};

/// Peak resident memory of `drift run` per grain without walls, bytes. Measured with
/// `/usr/bin/time -v` on release builds as the slope between two sizes of a scene (so the
/// process's own few MB drop out), the final checkpoint's copies included (the snapshot, its
/// encoding and its seal: three copies of about 230-280 B per grain): 1.45 kB for a 3D FCC
/// packing read from a CSV file (23328 and 108000 grains, 12 neighbours each, periodic x and
/// y, two walls) and 1.58 kB less four walls' 96 B for a quasi-2D hexagonal lattice (50000
/// and 200000 grains); rounded up to 1.7 kB.
pub const BYTES_PER_GRAIN: u64 = 1700;

/// Per grain and flat wall: the wall's tangential history slot of each grain (3 f64).
pub const BYTES_PER_GRAIN_WALL: u64 = 24;

/// Per grain and curved wall: two history slots (a cone's side and a face) and a candidate
/// entry.
pub const BYTES_PER_GRAIN_SURFACE: u64 = 64;

/// Per cell of the neighbour grid: its head index (an `i32`). The grid's cells are at least a
/// largest grain diameter wide and at most [`GRID_CELLS_PER_GRAIN`] per grain
/// ([`crate::model::neighbor::NeighborList::rebuild`]).
pub const BYTES_PER_CELL: u64 = 4;

/// The neighbour grid holds at most this many cells per grain.
pub const GRID_CELLS_PER_GRAIN: u64 = 8;

/// Expected peak memory of a run, bytes: `grains` grains, `walls` flat and `surfaces` curved
/// walls, a box of `cells` cubes of the largest grain diameter (the grid takes the smaller of
/// that and [`GRID_CELLS_PER_GRAIN`] per grain).
pub fn expected_bytes(grains: u64, walls: usize, surfaces: usize, cells: f64) -> u64 {
    let per = per_grain(walls, surfaces);
    let grid = (cells.max(1.0).min(u64::MAX as f64 / 8.0) as u64)
        .min(grains.saturating_mul(GRID_CELLS_PER_GRAIN).max(64));
    grains
        .saturating_mul(per)
        .saturating_add(grid * BYTES_PER_CELL)
}

/// The box's volume in cubes of the largest grain diameter `2 rmax` (at least one per axis).
pub fn box_cells(lo: [f64; 3], hi: [f64; 3], rmax: f64) -> f64 {
    (0..3)
        .map(|a| ((hi[a] - lo[a]) / (2.0 * rmax)).max(1.0))
        .product()
}

/// Bytes per grain with `walls` flat and `surfaces` curved walls.
pub fn per_grain(walls: usize, surfaces: usize) -> u64 {
    BYTES_PER_GRAIN
        + BYTES_PER_GRAIN_WALL * walls as u64
        + BYTES_PER_GRAIN_SURFACE * surfaces as u64
}

/// The largest grain count a source may deliver: at most `max_grains`
/// ([`super::MAX_GRAINS`]) and at most what fits in the memory limit; with the reason, for
/// messages.
pub fn grain_cap(max_grains: usize, walls: usize, surfaces: usize) -> (usize, String) {
    let limit = memory_limit();
    let per = per_grain(walls, surfaces);
    let fit = limit.bytes / per;
    if (fit as u128) < max_grains as u128 {
        (
            fit as usize,
            format!(
                "the memory limit {limit} holds {fit} grains at {} per grain (the estimated peak of a run)",
                human_bytes(per)
            ),
        )
    } else {
        (
            max_grains,
            format!("at most {max_grains} grains are supported"),
        )
    }
}

/// Refuse a scene whose expected memory (`grains` grains, see [`expected_bytes`]) exceeds the
/// limit; `field` and `value` name what sets the count in the message.
pub fn check(
    file: &str,
    field: &str,
    value: impl std::fmt::Display,
    grains: u64,
    walls: usize,
    surfaces: usize,
    cells: f64,
) -> Result<(), SceneError> {
    let limit = memory_limit();
    check_against(file, field, value, grains, walls, surfaces, cells, &limit)
}

/// [`check`] against a given limit.
pub fn check_against(
    file: &str,
    field: &str,
    value: impl std::fmt::Display,
    grains: u64,
    walls: usize,
    surfaces: usize,
    cells: f64,
    limit: &MemoryLimit,
) -> Result<(), SceneError> {
    let need = expected_bytes(grains, walls, surfaces, cells);
    if need > limit.bytes {
        return Err(SceneError::invalid(
            file,
            field,
            value,
            format!(
                "the run would need about {} of memory ({grains} grains at {} each, and the neighbour grid), more than the memory limit {limit}: lower the grain count or, if more memory is free, raise the limit with --max-memory",
                human_bytes(need),
                human_bytes(per_grain(walls, surfaces))
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scene_above_the_limit_is_refused_with_both_numbers() {
        let limit = MemoryLimit {
            bytes: 4_000_000_000,
            source: "a test".into(),
        };
        let e = check_against(
            "s.toml",
            "particles.rows",
            1000,
            10_000_000,
            2,
            0,
            1e6,
            &limit,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("field `particles.rows` = 1000")
                && e.contains("about 17.48 GB")
                && e.contains("memory limit 4.00 GB (a test)"),
            "{e}"
        );
        assert!(check_against("s.toml", "x", 1, 1000, 2, 0, 1e6, &limit).is_ok());
        assert_eq!(expected_bytes(u64::MAX, 1, 1, f64::INFINITY), u64::MAX);
        // a huge box costs the grid at most 8 cells per grain
        assert_eq!(
            expected_bytes(2, 0, 0, 3e11),
            2 * BYTES_PER_GRAIN + 64 * BYTES_PER_CELL
        );
    }
}
