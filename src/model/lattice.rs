//! Ordered monodisperse quasi-2D packings (paper Fig. 1b-g): a hexagonal lattice in the x-z
//! plane with named vacancy layouts, mirror images and replicas.
//!
//! # Geometry
//!
//! Sites are `(row, col)`, `row = 0..rows` from the floor up, `col = 0..columns` along x. With
//! radius `R`, floor at `z_f`, periodic x starting at `x_lo` and the lattice plane at `y`:
//!
//! ```text
//! x(row, col) = x_lo + R (2 col + 1)   (even rows)       z(row) = z_f + R + row sqrt(3) R
//! x(row, col) = x_lo + R (2 col)       (odd rows)        y      = the lattice plane
//! ```
//!
//! Neighbours in a row touch (spacing `2R`), rows are `sqrt(3) R` apart and alternate rows are
//! offset by `R`, so every grain touches its six neighbours; the bottom row touches the floor.
//! The x period is `2 R columns` (36 mm for the paper's `R = 2 mm` and our 9 columns).
//!
//! # Symmetries
//!
//! * [`Lattice::mirror_x`]: `x -> 2 x_lo + L - x` (i.e. `x -> -x` about the cell edge, modulo the
//!   period `L`). It maps the lattice onto itself exactly: even rows `col -> columns - 1 - col`,
//!   odd rows `col -> (columns - col) mod columns`. Its fixed lines are `x = x_lo` and
//!   `x = x_lo + L/2`; for 9 columns the even-row site `col = 4` (`x = 9R`, the cell centre) and
//!   the odd-row site `col = 0` (`x = x_lo`) are their own images.
//! * [`Lattice::reflect_z`]: reflection through the lattice's horizontal mid-plane,
//!   `row -> rows - 1 - row`. **"As far as the lattice allows"**: with an odd number of rows (our
//!   7) the image row has the same parity, hence the same x offset, and the map is an exact
//!   symmetry of the site set (`col` unchanged). With an even number of rows the image row has
//!   the other offset and no pure reflection maps sites onto sites; we then use the glide
//!   reflection (mid-plane reflection followed by a shift of `+R` along x: a site of an even
//!   row maps to `col + 1 mod columns`, a site of an odd row keeps `col`). In either case only the *sites* are
//!   reflected: gravity, the floor under row 0 and the free surface above the top row are not,
//!   so a reflected layout is not a mirror image of the physical packing (its defects sit near
//!   the free surface instead of near the plate).
//!
//! # Named layouts (the 7 x 9 module, [`Layout`])
//!
//! The paper's Fig. 1 images are not available to us, only the caption and the text: "the defect
//! nomenclature is related to the position of the grain that breaks the symmetry", N = 60, the
//! nine bottom grains `j in [1, 9]` are all present, and "site 4 is under the double defect" for
//! the two z-axis-mirrored configurations of Fig. 1b-c (the same bottom site for both). Our
//! reading (an assumption, see `report/packings/README.md`):
//!
//! * SD ([`SD_VACANCIES`]): the triangular triple vacancy `(1,4), (1,5), (2,4)` right above
//!   bottom site `(0,4)` at the cell centre (its two upper neighbours and the site straight above
//!   it), plus `(1,0)` on the other mirror line (x = 0): 4 vacancies, mirror-symmetric, 59 grains;
//! * BL is SD with a grain put back at `(1,4)`, bottom-left of the mirror line x = 9R: that grain
//!   ([`BL_GRAIN`]) is "the grain that breaks the symmetry". BL's vacancies are the double defect
//!   [`DOUBLE_DEFECT`] `(1,5), (2,4)` (adjacent, inclined at 60 degrees, over bottom site `(0,4)`)
//!   and `(1,0)`; 60 grains;
//! * BR is the exact mirror image of BL (grain back at `(1,5)`, double defect `(1,4), (2,4)`,
//!   still over bottom site `(0,4)`), TL the mid-plane reflection of BL (rows `1 -> 5`,
//!   `2 -> 4`) and TR the mirror image of TL;
//! * FC has no vacancy (63 grains).
//!
//! Why not a horizontal double defect such as `(1,4), (1,5)`: the grain above it has no support
//! from below and, under gravity, drops into it during settling (in 14 to 15 of 18 trial settles
//! per layout, and always at zero initial velocity); the layouts above keep every grain on its
//! site through a 0.5 s settle for all seeds tried at `velocity_std <= 0.01` m/s. Under
//! vibration they survive at Gamma = 0.7 (the scenes' value); at Gamma >= 1 the double defect
//! rises to the top row within 1-2 s.
//!
//! Random stream: the initial velocities draw from `Pcg64::new(seed, VELOCITY_STREAM)`, two
//! standard normals per grain (`vx` then `vz`) in site order.

use crate::model::state::State;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Rows of the paper's ordered module (assumed, see the module docs).
pub const MODULE_ROWS: usize = 7;
/// Sites per row of the paper's ordered module (the text's "nine bottom grains").
pub const MODULE_COLUMNS: usize = 9;

/// PCG stream of the initial Gaussian velocities of a lattice ("hexvel").
pub const VELOCITY_STREAM: u128 = 0x6865_7876_656c;

/// SD's vacancies, `(row, col)`: the triple vacancy over bottom site `(0,4)` and `(1,0)` on the
/// mirror line x = 0.
pub const SD_VACANCIES: [Site; 4] = [
    Site::new(1, 0),
    Site::new(1, 4),
    Site::new(1, 5),
    Site::new(2, 4),
];

/// The grain BL puts back into SD: "the grain that breaks the symmetry", bottom-left of the
/// mirror line x = 9R.
pub const BL_GRAIN: Site = Site::new(1, 4);

/// BL's double defect: two adjacent vacancies, `(1,5)` the upper-right neighbour of bottom site
/// `(0,4)` and `(2,4)` straight above that bottom site.
pub const DOUBLE_DEFECT: [Site; 2] = [Site::new(1, 5), Site::new(2, 4)];

/// A lattice site: `row` from the floor up, `col` along x.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Site {
    /// Row, 0 on the floor.
    pub row: usize,
    /// Column, 0 at the cell's left edge.
    pub col: usize,
}

impl Site {
    /// The site at `row`, `col`.
    pub const fn new(row: usize, col: usize) -> Site {
        Site { row, col }
    }
}

/// The named vacancy layouts of the paper's ordered quasi-2D packings (Fig. 1b-g), defined on the
/// [`MODULE_ROWS`] x [`MODULE_COLUMNS`] module.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    /// Full crystal, no vacancy (63 grains).
    Fc,
    /// Symmetric defects: a triple vacancy over the centre bottom grain and one at x = 0 (59).
    Sd,
    /// Double defect at the bottom, symmetry-breaking grain at the bottom-left (60 grains).
    Bl,
    /// Mirror image of BL.
    Br,
    /// Mid-plane reflection of BL.
    Tl,
    /// Mirror image of TL.
    Tr,
}

impl Layout {
    /// Every layout, in the order of the report.
    pub const ALL: [Layout; 6] = [
        Layout::Fc,
        Layout::Sd,
        Layout::Bl,
        Layout::Br,
        Layout::Tl,
        Layout::Tr,
    ];

    /// The paper's name (`"BL"`).
    pub fn name(self) -> &'static str {
        match self {
            Layout::Fc => "FC",
            Layout::Sd => "SD",
            Layout::Bl => "BL",
            Layout::Br => "BR",
            Layout::Tl => "TL",
            Layout::Tr => "TR",
        }
    }

    /// The scene-file key (`"bl"`).
    pub fn key(self) -> &'static str {
        match self {
            Layout::Fc => "fc",
            Layout::Sd => "sd",
            Layout::Bl => "bl",
            Layout::Br => "br",
            Layout::Tl => "tl",
            Layout::Tr => "tr",
        }
    }

    /// The layout of a scene-file key (`"bl"`), if any.
    pub fn from_name(key: &str) -> Option<Layout> {
        Layout::ALL.into_iter().find(|l| l.key() == key)
    }

    /// The vacancies on the module lattice, sorted.
    pub fn vacancies(self) -> Vec<Site> {
        let m = Lattice::module(1.0);
        let bl: Vec<Site> = SD_VACANCIES
            .iter()
            .copied()
            .filter(|&s| s != BL_GRAIN)
            .collect();
        let mut v = match self {
            Layout::Fc => Vec::new(),
            Layout::Sd => SD_VACANCIES.to_vec(),
            Layout::Bl => bl,
            Layout::Br => m.mirror_sites_x(&bl),
            Layout::Tl => m.reflect_sites_z(&bl),
            Layout::Tr => m.mirror_sites_x(&m.reflect_sites_z(&bl)),
        };
        v.sort();
        v
    }

    /// The site of the grain that breaks the symmetry (the SD vacancy this layout fills, mapped
    /// like the layout); `None` for FC and SD.
    pub fn symmetry_breaking_grain(self) -> Option<Site> {
        let m = Lattice::module(1.0);
        match self {
            Layout::Fc | Layout::Sd => None,
            Layout::Bl => Some(BL_GRAIN),
            Layout::Br => Some(m.mirror_x(BL_GRAIN)),
            Layout::Tl => Some(m.reflect_z(BL_GRAIN)),
            Layout::Tr => Some(m.mirror_x(m.reflect_z(BL_GRAIN))),
        }
    }
}

/// A hexagonal lattice of equal spheres in the x-z plane (see the module docs for the formula).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice {
    /// Grain radius, m.
    pub radius: f64,
    /// Number of rows (along z).
    pub rows: usize,
    /// Number of sites per row (along x).
    pub columns: usize,
    /// Left edge of the periodic cell along x, m.
    pub x_lo: f64,
    /// The lattice plane, m.
    pub y: f64,
    /// The floor the bottom row touches, m.
    pub floor: f64,
}

impl Lattice {
    /// `rows` x `columns` sites of radius `radius` (m), cell from x = 0, floor at z = 0, plane at
    /// y = `radius` (the middle of a gap of one diameter).
    pub fn hexagonal(radius: f64, rows: usize, columns: usize) -> Lattice {
        Lattice {
            radius,
            rows,
            columns,
            x_lo: 0.0,
            y: radius,
            floor: 0.0,
        }
    }

    /// The paper's 7 x 9 module.
    pub fn module(radius: f64) -> Lattice {
        Lattice::hexagonal(radius, MODULE_ROWS, MODULE_COLUMNS)
    }

    /// Place the cell: left edge `x_lo`, plane `y`, floor `floor` (m).
    pub fn placed(self, x_lo: f64, y: f64, floor: f64) -> Lattice {
        Lattice {
            x_lo,
            y,
            floor,
            ..self
        }
    }

    /// The x period `2 R columns`, m.
    pub fn period_x(&self) -> f64 {
        2.0 * self.radius * self.columns as f64
    }

    /// Row spacing `sqrt(3) R`, m.
    pub fn row_spacing(&self) -> f64 {
        3f64.sqrt() * self.radius
    }

    /// Height of the top of the top row above the floor, `2R + (rows - 1) sqrt(3) R`, m.
    pub fn height(&self) -> f64 {
        2.0 * self.radius + self.rows.saturating_sub(1) as f64 * self.row_spacing()
    }

    /// Every site, row by row from the floor, each row by increasing col.
    pub fn sites(&self) -> Vec<Site> {
        (0..self.rows)
            .flat_map(|row| (0..self.columns).map(move |col| Site { row, col }))
            .collect()
    }

    /// True when the site exists on this lattice.
    pub fn contains(&self, s: Site) -> bool {
        s.row < self.rows && s.col < self.columns
    }

    /// Centre of a site, m.
    pub fn position(&self, s: Site) -> [f64; 3] {
        let r = self.radius;
        let offset = if s.row % 2 == 0 { 1.0 } else { 0.0 };
        [
            self.x_lo + r * (2.0 * s.col as f64 + offset),
            self.y,
            self.floor + r + s.row as f64 * self.row_spacing(),
        ]
    }

    /// The site at `pos` (within `tol` m, x taken modulo the period), if any.
    pub fn site_of(&self, pos: [f64; 3], tol: f64) -> Option<Site> {
        let l = self.period_x();
        let row = ((pos[2] - self.floor - self.radius) / self.row_spacing()).round();
        if !(row >= 0.0 && row < self.rows as f64) {
            return None;
        }
        let row = row as usize;
        let offset = if row % 2 == 0 { 1.0 } else { 0.0 };
        let u = (pos[0] - self.x_lo) / self.radius - offset;
        let col = (u / 2.0).round().rem_euclid(self.columns as f64) as usize % self.columns;
        let s = Site { row, col };
        let p = self.position(s);
        let mut dx = pos[0] - p[0];
        dx -= l * (dx / l).round();
        let d = (dx * dx + (pos[1] - p[1]).powi(2) + (pos[2] - p[2]).powi(2)).sqrt();
        (d <= tol).then_some(s)
    }

    /// The mirror image of a site under `x -> 2 x_lo + L - x` (exact; see the module docs).
    pub fn mirror_x(&self, s: Site) -> Site {
        let n = self.columns;
        let col = if s.row % 2 == 0 {
            n - 1 - s.col
        } else {
            (n - s.col) % n
        };
        Site { row: s.row, col }
    }

    /// The mid-plane reflection of a site, `row -> rows - 1 - row`: exact for an odd number of
    /// rows, a glide reflection (shift `+R` along x) for an even number (module docs).
    pub fn reflect_z(&self, s: Site) -> Site {
        let row = self.rows.saturating_sub(1 + s.row);
        let col = if self.rows % 2 == 1 || s.row % 2 == 1 {
            s.col
        } else {
            (s.col + 1) % self.columns
        };
        Site { row, col }
    }

    /// [`Lattice::mirror_x`] of every site, sorted.
    pub fn mirror_sites_x(&self, sites: &[Site]) -> Vec<Site> {
        let mut v: Vec<Site> = sites.iter().map(|&s| self.mirror_x(s)).collect();
        v.sort();
        v
    }

    /// [`Lattice::reflect_z`] of every site, sorted.
    pub fn reflect_sites_z(&self, sites: &[Site]) -> Vec<Site> {
        let mut v: Vec<Site> = sites.iter().map(|&s| self.reflect_z(s)).collect();
        v.sort();
        v
    }

    /// The occupied sites (every site not in `vacancies`), in site order.
    pub fn occupied(&self, vacancies: &[Site]) -> Vec<Site> {
        self.sites()
            .into_iter()
            .filter(|s| !vacancies.contains(s))
            .collect()
    }

    /// Grains on the occupied sites, at rest, in site order (`id` = 1 + index).
    pub fn state(&self, vacancies: &[Site], density: f64) -> State {
        let mut st = State::default();
        for s in self.occupied(vacancies) {
            st.push(self.radius, density, self.position(s), [0.0; 3], [0.0; 3]);
        }
        st
    }
}

/// Replicate a module's vacancies `copies` times along x: module `k` occupies columns
/// `k columns .. (k + 1) columns` of a lattice `copies` times wider. Exact (a translation by the
/// module period maps the lattice onto itself). Replicas along z are not provided: a 7-row module
/// stacked on another starts on a row of the other parity, so the copy would be shifted by `R`.
pub fn tile_x(vacancies: &[Site], columns: usize, copies: usize) -> Vec<Site> {
    let mut v: Vec<Site> = (0..copies)
        .flat_map(|k| {
            vacancies.iter().map(move |s| Site {
                row: s.row,
                col: s.col + k * columns,
            })
        })
        .collect();
    v.sort();
    v
}

/// Gaussian initial velocities: `vx, vz ~ N(0, std^2)` (m/s), drawn from
/// `Pcg64::new(seed, VELOCITY_STREAM)` in index order, `vx` then `vz` for each grain. `vy = 0`:
/// the grains touch both side walls (gap = one diameter), so any `vy` would only feed wall
/// collisions. Angular velocities are set to zero.
pub fn gaussian_velocities(st: &mut State, std: f64, seed: u64) {
    let mut rng = rand_pcg::Pcg64::new(seed as u128, VELOCITY_STREAM);
    for k in 0..st.len() {
        let vx: f64 = StandardNormal.sample(&mut rng);
        let vz: f64 = StandardNormal.sample(&mut rng);
        st.vel[k] = [std * vx, 0.0, std * vz];
        st.omega[k] = [0.0; 3];
    }
}

/// The mirror image of a state under `x -> 2 x_lo + L - x` (L = `period`, m), grain by grain in
/// the same order: positions mirrored and wrapped back into `[x_lo, x_lo + L)` with the image
/// counts adjusted so the unwrapped position is mirrored too, `v_x -> -v_x`, and the angular
/// velocity (a pseudovector) `(w_x, w_y, w_z) -> (w_x, -w_y, -w_z)`. Forces and torques are
/// mirrored the same way.
pub fn mirrored_x(st: &State, x_lo: f64, period: f64) -> State {
    let mut m = st.clone();
    for k in 0..m.len() {
        // unwrapped u = x + n L  ->  u' = 2 x_lo + L - u = (2 x_lo + L - x) - n L
        let mut x = 2.0 * x_lo + period - st.pos[k][0];
        let mut n = -st.image[k][0];
        if x >= x_lo + period {
            x -= period;
            n += 1;
        }
        if x < x_lo {
            x += period;
            n -= 1;
        }
        m.pos[k][0] = x;
        m.image[k][0] = n;
        m.vel[k][0] = -st.vel[k][0];
        m.omega[k] = [st.omega[k][0], -st.omega[k][1], -st.omega[k][2]];
        m.force[k][0] = -st.force[k][0];
        m.torque[k] = [st.torque[k][0], -st.torque[k][1], -st.torque[k][2]];
    }
    m
}

/// Rows of the eight-column reading's lattice: 8 rows of 8 sites (64 sites; 60 grains for SD's
/// four vacancies).
pub const EIGHT_COLUMN_ROWS: usize = 8;
/// Sites per row of the eight-column reading: the 32 mm period the paper's text gives for the
/// quasi-2D setups, `32 mm / (2 R)` with `R = 2 mm`.
pub const EIGHT_COLUMNS: usize = 8;

/// A reading of the paper's Fig. 1b-g, whose images are not in the LaTeX source: where the
/// vacancies of the named layouts sit. Each reading keeps about 60 grains, FC without vacancy,
/// SD symmetric under `x -> -x`, BR the exact mirror image of BL and TR of TL. What the
/// readings share: "the defect nomenclature is related to the position of the grain that breaks
/// the symmetry"; SD's "four symmetric defects" are a triangular cluster of three vacancies
/// centred on a mirror line plus a single vacancy on the other mirror line; the asymmetric
/// layouts put one grain back into such a cluster, leaving a double defect ("site 4 is under
/// the double defect" for the z-mirrored pair of Fig. 1b-c).
///
/// * [`Reading::PlateMirror`] (today's reading, `report/packings/README.md`): 7 x 9 sites; the
///   B cluster is the up-pointing triangle `(1,4), (1,5), (2,4)` over bottom site `(0,4)` with
///   the single at `(1,0)`; BL puts the grain back at `(1,4)`; the T layouts are the B layouts
///   reflected through the packing's mid-plane (`row -> 6 - row`), so their double defect sits
///   under the free surface.
/// * [`Reading::ClusterFlip`]: 7 x 9 sites; the B layouts as in `PlateMirror`; "T" names the
///   place of the symmetry-breaking grain within a defect cluster kept near the plate: the
///   cluster and its single are reflected through the horizontal line of the cluster's apex
///   row (row 2), which maps the lattice's sites onto sites (rows 1 and 3 have the same
///   parity): TL = `(3,0), (2,4), (3,5)` (the down-pointing triangle `(2,4), (3,4), (3,5)`
///   with the grain back at its top-left `(3,4)`).
/// * [`Reading::EightColumns`]: 8 x 8 sites with the 32 mm period of the text (FC 64, SD 60,
///   the asymmetric layouts 61 grains). With 8 columns the mirror lines `x = 0` and `x = 8R`
///   pass through odd-row sites, so a centred triangle has its apex on an odd row: the lowest
///   up-pointing one is `(2,3), (2,4), (3,4)` (base in row 2, the B cluster) and the lowest
///   down-pointing one `(1,4), (2,3), (2,4)` (the T cluster, its reflection through row 2); SD
///   = the B cluster + `(1,0)`; BL puts the grain back at the cluster's bottom-left `(2,3)`;
///   the T layouts are the B layouts reflected through row 2 (the single goes to `(3,0)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reading {
    /// Today's reading: T layouts reflected through the packing's mid-plane.
    PlateMirror,
    /// T layouts reflected through the cluster's own row, near the plate.
    ClusterFlip,
    /// 8 sites per row (32 mm period), clusters near the plate.
    EightColumns,
}

impl Reading {
    /// Every reading, in the order of the report (the order also breaks ties of the selection
    /// rule).
    pub const ALL: [Reading; 3] = [
        Reading::PlateMirror,
        Reading::ClusterFlip,
        Reading::EightColumns,
    ];

    /// The name used on the command line and in the report (`plate_mirror`).
    pub fn name(self) -> &'static str {
        match self {
            Reading::PlateMirror => "plate_mirror",
            Reading::ClusterFlip => "cluster_flip",
            Reading::EightColumns => "eight_columns",
        }
    }

    /// The reading of a name, if any.
    pub fn from_name(name: &str) -> Option<Reading> {
        Reading::ALL.into_iter().find(|r| r.name() == name)
    }

    /// One line saying what the reading is.
    pub fn description(self) -> &'static str {
        match self {
            Reading::PlateMirror => {
                "7 x 9 sites (36 mm); B cluster (1,4),(1,5),(2,4) + single (1,0) near the plate; \
                 T = B reflected through the packing's mid-plane (defects under the free surface)"
            }
            Reading::ClusterFlip => {
                "7 x 9 sites (36 mm); B as plate_mirror; T = the cluster reflected through its own \
                 apex row 2 (down-pointing triangle (2,4),(3,4),(3,5), single (3,0)), kept near the plate"
            }
            Reading::EightColumns => {
                "8 x 8 sites (32 mm, the text's period); B cluster (2,3),(2,4),(3,4) + single (1,0); \
                 T = reflected through row 2 (cluster (1,4),(2,3),(2,4), single (3,0))"
            }
        }
    }

    /// The lattice's rows and columns.
    pub fn shape(self) -> (usize, usize) {
        match self {
            Reading::PlateMirror | Reading::ClusterFlip => (MODULE_ROWS, MODULE_COLUMNS),
            Reading::EightColumns => (EIGHT_COLUMN_ROWS, EIGHT_COLUMNS),
        }
    }

    /// The reading's lattice of radius `radius` (m), placed at the origin.
    pub fn lattice(self, radius: f64) -> Lattice {
        let (rows, columns) = self.shape();
        Lattice::hexagonal(radius, rows, columns)
    }

    /// SD's four vacancies: the B cluster and the single.
    fn sd(self) -> Vec<Site> {
        match self {
            Reading::PlateMirror | Reading::ClusterFlip => SD_VACANCIES.to_vec(),
            Reading::EightColumns => vec![
                Site::new(1, 0),
                Site::new(2, 3),
                Site::new(2, 4),
                Site::new(3, 4),
            ],
        }
    }

    /// The grain BL puts back into SD (the bottom-left of the B cluster).
    fn bl_grain(self) -> Site {
        match self {
            Reading::PlateMirror | Reading::ClusterFlip => BL_GRAIN,
            Reading::EightColumns => Site::new(2, 3),
        }
    }

    /// The map from a B layout's sites to the T layout's: the mid-plane reflection for
    /// `PlateMirror`, the reflection through row 2 otherwise (`row -> 4 - row`, exact on the
    /// sites because rows `r` and `4 - r` have the same parity).
    fn to_t(self, s: Site) -> Site {
        match self {
            Reading::PlateMirror => self.lattice(1.0).reflect_z(s),
            Reading::ClusterFlip | Reading::EightColumns => Site::new(4 - s.row, s.col),
        }
    }

    /// The vacancies of a named layout under this reading, sorted.
    pub fn vacancies(self, layout: Layout) -> Vec<Site> {
        let m = self.lattice(1.0);
        let bl: Vec<Site> = self
            .sd()
            .into_iter()
            .filter(|&s| s != self.bl_grain())
            .collect();
        let tl: Vec<Site> = bl.iter().map(|&s| self.to_t(s)).collect();
        let mut v = match layout {
            Layout::Fc => Vec::new(),
            Layout::Sd => self.sd(),
            Layout::Bl => bl,
            Layout::Br => m.mirror_sites_x(&bl),
            Layout::Tl => tl,
            Layout::Tr => m.mirror_sites_x(&tl),
        };
        v.sort();
        v
    }

    /// The grain that breaks the symmetry of a layout (`None` for FC and SD).
    pub fn symmetry_breaking_grain(self, layout: Layout) -> Option<Site> {
        let m = self.lattice(1.0);
        let g = self.bl_grain();
        match layout {
            Layout::Fc | Layout::Sd => None,
            Layout::Bl => Some(g),
            Layout::Br => Some(m.mirror_x(g)),
            Layout::Tl => Some(self.to_t(g)),
            Layout::Tr => Some(m.mirror_x(self.to_t(g))),
        }
    }
}

impl Lattice {
    /// `sites` translated by `k` columns along x: `(row, col) -> (row, (col + k) mod columns)`
    /// (a translation by `2 k R`, which maps the lattice onto itself), sorted.
    pub fn translate_sites(&self, sites: &[Site], k: usize) -> Vec<Site> {
        let mut v: Vec<Site> = sites
            .iter()
            .map(|s| Site::new(s.row, (s.col + k) % self.columns))
            .collect();
        v.sort();
        v
    }

    /// Whether a vacancy set is its own mirror image under some mirror line of the periodic
    /// lattice: `x -> -x` about any of its mirror lines is [`Lattice::mirror_x`] followed by a
    /// translation by whole columns.
    pub fn is_mirror_symmetric(&self, sites: &[Site]) -> bool {
        let mut own = sites.to_vec();
        own.sort();
        let m = self.mirror_sites_x(sites);
        (0..self.columns).any(|k| self.translate_sites(&m, k) == own)
    }

    /// Whether two vacancy sets are the same layout up to a translation by whole columns.
    pub fn same_layout(&self, a: &[Site], b: &[Site]) -> bool {
        let mut b = b.to_vec();
        b.sort();
        (0..self.columns).any(|k| self.translate_sites(a, k) == b)
    }
}
