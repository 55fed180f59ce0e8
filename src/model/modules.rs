//! Ordered packings made of replicated modules (paper, "System's size effects", Fig. 4d and the
//! supplement's Fig. "SystemSize" a): the ordered module of about 60 grains "replicated N times
//! along both the x and the z axis. Each replica can be with or without defects so that a
//! concentration of defects c can be defined as the number of asymmetric modules over N";
//! horizontally `c = {1/N, 0.5, 1}`; in the vertical stack "the highest module is without
//! defects".
//!
//! A [`Module`] is a `rows x columns` patch of the hexagonal lattice of [`super::lattice`] with
//! the vacancies of its *defective* (asymmetric) version; the defect-free version is the full
//! crystal of the same patch. Which vacancies make the asymmetric module is the layout reading
//! (`Layout` of [`super::lattice`] today, or any other reading): every builder here takes it as
//! data.
//!
//! # Horizontal rows ([`row_of_modules`])
//!
//! Module `k` (`k = 0 .. N-1`) occupies columns `k columns .. (k + 1) columns` of a lattice of
//! `rows` rows and `N columns` columns, x period `N` times the module's: an exact translation
//! by `k` module periods ([`super::lattice::tile_x`]). Which modules are defective:
//! [`spread_defects`] spreads `n_defective` of them evenly, module indices
//! `floor(i N / n_defective)`, `i = 0 .. n_defective - 1` (c = 1/N: module 0; c = 0.5: every
//! other module, 0, 2, 4, ...; c = 1: all). The number of defective modules for a
//! concentration is [`Concentration::defective_modules`].
//!
//! # Vertical stacks ([`stack_of_modules`])
//!
//! Module `k` occupies rows `k rows .. (k + 1) rows` of a lattice of `N rows` rows and the
//! module's columns. When `k rows` is odd, lattice row `k rows` has the other x offset than the
//! module's row 0 (even rows are offset by `R`, odd rows are not), so a vertical translation
//! alone does not map the module onto the lattice. The translation by
//! `(-R, k rows sqrt(3) R)` does (it is `k rows (R, sqrt(3) R)` minus `(k rows + 1) / 2` row
//! periods `2R`, a lattice vector): a module vacancy `(r, c)` goes to
//! `(r + k rows, c)` on an even module row and to `(r + k rows, c - 1 mod columns)` on an odd
//! module row. Every module of the stack is therefore an exact copy of the module, shifted by
//! `-R` along x for odd `k rows` (harmless: x is periodic), with no glide reflection. With an
//! even number of rows no shift occurs. The top module (`k = N - 1`) is defect-free for
//! `N >= 2` (the supplement's "the highest module is without defects"); the others are
//! defective. `N = 1` is the defective module alone (the base system, the same packing as the
//! horizontal `N = 1`).

use super::lattice::{Lattice, Site};
use serde::{Deserialize, Serialize};

/// The replicated unit: a `rows x columns` patch and the vacancies of its defective version.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Module {
    /// Rows of the patch (along z).
    pub rows: usize,
    /// Sites per row (along x).
    pub columns: usize,
    /// Vacancies of the asymmetric module on the patch, sorted; the defect-free module has
    /// none.
    pub defect_vacancies: Vec<Site>,
}

impl Module {
    /// A module; errors when a vacancy lies outside the patch, repeats, or the patch is empty.
    pub fn new(rows: usize, columns: usize, defect_vacancies: &[Site]) -> Result<Module, String> {
        if rows == 0 || columns == 0 {
            return Err(format!(
                "module of {rows} x {columns} sites: needs at least one row and one column"
            ));
        }
        let mut v = defect_vacancies.to_vec();
        v.sort();
        for w in v.windows(2) {
            if w[0] == w[1] {
                return Err(format!(
                    "module vacancy (row {}, col {}) is listed twice",
                    w[0].row, w[0].col
                ));
            }
        }
        if let Some(s) = v.iter().find(|s| s.row >= rows || s.col >= columns) {
            return Err(format!(
                "module vacancy (row {}, col {}) is outside the {rows} x {columns} module",
                s.row, s.col
            ));
        }
        Ok(Module {
            rows,
            columns,
            defect_vacancies: v,
        })
    }

    /// Grains of the defective module.
    pub fn defective_grains(&self) -> usize {
        self.rows * self.columns - self.defect_vacancies.len()
    }

    /// Grains of the defect-free module (the full crystal of the patch).
    pub fn free_grains(&self) -> usize {
        self.rows * self.columns
    }

    /// The module's lattice with grain radius `radius` (m), cell from x = 0, floor at z = 0.
    pub fn lattice(&self, radius: f64) -> Lattice {
        Lattice::hexagonal(radius, self.rows, self.columns)
    }
}

/// A defect concentration `c` = asymmetric modules / N of the paper's horizontal scaling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Concentration {
    /// `c = 1/N`: one asymmetric module.
    OneModule,
    /// `c = 0.5`: half of the modules (`N` even).
    Half,
    /// `c = 1`: every module.
    All,
}

impl Concentration {
    /// The three concentrations of the paper, in its order.
    pub const ALL: [Concentration; 3] = [
        Concentration::OneModule,
        Concentration::Half,
        Concentration::All,
    ];

    /// Short label: `c1n`, `c05`, `c1`.
    pub fn key(self) -> &'static str {
        match self {
            Concentration::OneModule => "c1n",
            Concentration::Half => "c05",
            Concentration::All => "c1",
        }
    }

    /// The paper's notation: `c = 1/N`, `c = 0.5`, `c = 1`.
    pub fn name(self) -> &'static str {
        match self {
            Concentration::OneModule => "c = 1/N",
            Concentration::Half => "c = 0.5",
            Concentration::All => "c = 1",
        }
    }

    /// Number of asymmetric modules among `n`; errors for `n = 0` and for `c = 0.5` with an
    /// odd `n` (no whole number of modules gives it).
    pub fn defective_modules(self, n: usize) -> Result<usize, String> {
        if n == 0 {
            return Err("a packing needs at least one module".into());
        }
        match self {
            Concentration::OneModule => Ok(1),
            Concentration::All => Ok(n),
            Concentration::Half if n % 2 == 0 => Ok(n / 2),
            Concentration::Half => Err(format!(
                "c = 0.5 needs an even number of modules, got N = {n}"
            )),
        }
    }
}

/// Which of `n` modules are defective when `n_defective` of them are, spread evenly: indices
/// `floor(i n / n_defective)`, `i = 0 .. n_defective - 1` (module doc). `n_defective <= n`.
pub fn spread_defects(n: usize, n_defective: usize) -> Vec<bool> {
    let mut d = vec![false; n];
    let k = n_defective.min(n);
    for i in 0..k {
        d[i * n / k] = true;
    }
    d
}

/// A packing of `N` modules on one lattice: its size, vacancies and which modules are
/// defective.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModulePacking {
    /// Rows of the whole lattice.
    pub rows: usize,
    /// Columns of the whole lattice (sites per row).
    pub columns: usize,
    /// Vacancies of the whole lattice, sorted.
    pub vacancies: Vec<Site>,
    /// Per module (left to right, or bottom to top), whether it is the asymmetric one.
    pub defective: Vec<bool>,
    /// `true` for a vertical stack, `false` for a horizontal row.
    pub stacked: bool,
}

impl ModulePacking {
    /// Number of modules `N`.
    pub fn modules(&self) -> usize {
        self.defective.len()
    }

    /// Grain count: sites minus vacancies.
    pub fn grains(&self) -> usize {
        self.rows * self.columns - self.vacancies.len()
    }

    /// The concentration actually built: defective modules / N.
    pub fn concentration(&self) -> f64 {
        self.defective.iter().filter(|&&d| d).count() as f64 / self.modules() as f64
    }

    /// The whole lattice with grain radius `radius` (m), cell from x = 0, floor at z = 0; its x
    /// period is `2 radius columns`.
    pub fn lattice(&self, radius: f64) -> Lattice {
        Lattice::hexagonal(radius, self.rows, self.columns)
    }

    /// The vacancies of module `k` in module coordinates (undoing the placement of the module
    /// doc), sorted: equal to the module's `defect_vacancies` for a defective module and empty
    /// for a defect-free one when the packing was built by this module's builders.
    pub fn module_vacancies(&self, module: &Module, k: usize) -> Vec<Site> {
        let mut v: Vec<Site> = if self.stacked {
            let r0 = k * module.rows;
            let shift = r0 % 2;
            self.vacancies
                .iter()
                .filter(|s| s.row >= r0 && s.row < r0 + module.rows)
                .map(|s| {
                    let r = s.row - r0;
                    let c = if r % 2 == 1 {
                        (s.col + shift) % module.columns
                    } else {
                        s.col
                    };
                    Site::new(r, c)
                })
                .collect()
        } else {
            let c0 = k * module.columns;
            self.vacancies
                .iter()
                .filter(|s| s.col >= c0 && s.col < c0 + module.columns)
                .map(|s| Site::new(s.row, s.col - c0))
                .collect()
        };
        v.sort();
        v
    }
}

/// `N = defective.len()` modules side by side along x, module `k` defective when
/// `defective[k]` (module doc). Errors for `N = 0`.
pub fn row_of_modules(module: &Module, defective: &[bool]) -> Result<ModulePacking, String> {
    let n = defective.len();
    if n == 0 {
        return Err("a row of modules needs at least one module".into());
    }
    let mut vacancies: Vec<Site> = defective
        .iter()
        .enumerate()
        .filter(|(_, &d)| d)
        .flat_map(|(k, _)| {
            module.defect_vacancies.iter().map(move |s| Site {
                row: s.row,
                col: s.col + k * module.columns,
            })
        })
        .collect();
    vacancies.sort();
    Ok(ModulePacking {
        rows: module.rows,
        columns: n * module.columns,
        vacancies,
        defective: defective.to_vec(),
        stacked: false,
    })
}

/// `n` modules side by side with defect concentration `c`, the defective ones spread by
/// [`spread_defects`].
pub fn row_with_concentration(
    module: &Module,
    n: usize,
    c: Concentration,
) -> Result<ModulePacking, String> {
    let k = c.defective_modules(n)?;
    row_of_modules(module, &spread_defects(n, k))
}

/// `n` modules stacked along z, every one defective except the top one for `n >= 2` (module
/// doc). Errors for `n = 0`.
pub fn stack_of_modules(module: &Module, n: usize) -> Result<ModulePacking, String> {
    if n == 0 {
        return Err("a stack of modules needs at least one module".into());
    }
    let defective: Vec<bool> = (0..n).map(|k| n == 1 || k + 1 < n).collect();
    let mut vacancies = Vec::new();
    for (k, &d) in defective.iter().enumerate() {
        if !d {
            continue;
        }
        let r0 = k * module.rows;
        let shift = r0 % 2;
        for s in &module.defect_vacancies {
            let col = if s.row % 2 == 1 {
                (s.col + module.columns - shift) % module.columns
            } else {
                s.col
            };
            vacancies.push(Site::new(s.row + r0, col));
        }
    }
    vacancies.sort();
    Ok(ModulePacking {
        rows: n * module.rows,
        columns: module.columns,
        vacancies,
        defective,
        stacked: true,
    })
}
