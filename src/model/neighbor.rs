//! Cell list with a skin and a deterministic pair list carrying the tangential history.
//!
//! Pairs `(i, j)` with `i < j` whose minimum-image distance is below `cutoff = 2 R_max + skin`
//! are listed in increasing `(i, j)` order, whatever the cell layout, so the force summation
//! order is a function of the positions at the last rebuild only. The list is rebuilt when some
//! grain moved more than half the skin since the last rebuild (the LAMMPS `neigh_modify check
//! yes` criterion). On a rebuild the history of every pair present in both lists is carried over
//! by a merge on the sorted keys; a pair that left the list was not touching (its history was
//! already zero).
//!
//! With the radii given, a pair is listed when its distance is below `R_i + R_j + skin`
//! (the cell size stays `2 R_max + skin`), which keeps small-small pairs of polydisperse
//! packings out of the list.
//!
//! The skin is clamped so that every periodic length is at least `2 * cutoff`: then exactly one
//! image of each grain can be within the cutoff, the minimum image is the contact, and the pair
//! key `(i, j)` survives boundary crossings.

/// The neighbour list and the per-pair tangential history.
#[derive(Debug, Clone, Default)]
pub struct NeighborList {
    /// Skin, m (after [`clamp_skin`]).
    pub skin: f64,
    /// Cell size and largest pair distance listed: `2 R_max + skin`, m.
    pub cutoff: f64,
    /// Pairs `(i, j)`, `i < j`, sorted.
    pub pairs: Vec<[u32; 2]>,
    /// Vector added to `x_j` to get the image of `j` nearest to `i` (multiples of the periods).
    pub shift: Vec<[f64; 3]>,
    /// The same shift as an index into [`NeighborList::shift_table`] (base-3 digits per axis:
    /// 0 none, 1 `+L`, 2 `-L`): one byte per pair for the force loop.
    pub shift_code: Vec<u8>,
    /// The shift vectors by code (entries 27..32 unused), holding the very values in `shift`.
    pub shift_table: [[f64; 3]; 32],
    /// Tangential spring (history) of each pair, m; zero while the pair does not touch. Written
    /// by the engine's force evaluation and by [`NeighborList::rebuild`] only: the engine
    /// remembers which pairs touched in its last evaluation and clears the history of those
    /// alone until the next rebuild.
    pub shear: Vec<[f64; 3]>,
    /// Positions at the last rebuild.
    pub xref: Vec<[f64; 3]>,
    /// Number of rebuilds so far.
    pub rebuilds: u64,
    /// Whether pairs carry a tangential history (false: `shear` stays empty).
    pub history: bool,
    /// Grain radii for per-pair cutoffs `R_i + R_j + skin` (LAMMPS "size" lists); empty means
    /// the single cutoff `2 R_max + skin` for every pair.
    pub radius: Vec<f64>,
    cell_head: Vec<i32>,
    cell_next: Vec<i32>,
    /// The single-range search's scratch space.
    spare: Segment,
}

/// The cell grid of one rebuild ([`NeighborList::bin`]): the binned region, the cell counts
/// and the periodic shifts.
#[derive(Debug, Clone, Copy)]
pub struct Grid {
    blo: [f64; 3],
    blen: [f64; 3],
    nc: [usize; 3],
    per: [f64; 3],
    periodic: [bool; 3],
}

impl Grid {
    /// The cell of a point (points outside the binned region go to the nearest cell).
    #[inline]
    fn cell_of(&self, p: &[f64; 3]) -> [usize; 3] {
        let mut c = [0usize; 3];
        for a in 0..3 {
            let f = ((p[a] - self.blo[a]) / self.blen[a] * self.nc[a] as f64).floor();
            c[a] = if f.is_finite() {
                (f.max(0.0) as usize).min(self.nc[a] - 1)
            } else {
                0
            };
        }
        c
    }

    #[inline]
    fn flat(&self, c: [usize; 3]) -> usize {
        let nc = self.nc;
        (c[2] * nc[1] + c[1]) * nc[0] + c[0]
    }
}

/// The pairs one [`NeighborList::search`] found for a range of grains, in list order, with
/// their periodic shifts (vectors and codes), and the search's scratch space.
#[derive(Debug, Clone, Default)]
pub struct Segment {
    /// Pairs `(i, j)`, `i < j`, sorted.
    pub pairs: Vec<[u32; 2]>,
    /// Their shifts (see [`NeighborList::shift`]).
    pub shift: Vec<[f64; 3]>,
    /// Their shift codes (see [`NeighborList::shift_code`]).
    pub code: Vec<u8>,
    js: Vec<(u32, [f64; 3], u8)>,
    cells: Vec<usize>,
}

/// Box geometry needed by the list.
#[derive(Debug, Clone, Copy)]
pub struct BoxGeom {
    /// Lower corner, m.
    pub lo: [f64; 3],
    /// Upper corner, m.
    pub hi: [f64; 3],
    /// Periodic along x, y, z.
    pub periodic: [bool; 3],
}

impl BoxGeom {
    /// Length along each axis.
    pub fn len(&self) -> [f64; 3] {
        [
            self.hi[0] - self.lo[0],
            self.hi[1] - self.lo[1],
            self.hi[2] - self.lo[2],
        ]
    }

    /// Period along each axis (0 where not periodic).
    pub fn periods(&self) -> [f64; 3] {
        let l = self.len();
        [
            if self.periodic[0] { l[0] } else { 0.0 },
            if self.periodic[1] { l[1] } else { 0.0 },
            if self.periodic[2] { l[2] } else { 0.0 },
        ]
    }
}

/// Largest skin allowed by the periodic lengths: `L >= 2 (2 R_max + skin)`.
pub fn clamp_skin(skin: f64, rmax: f64, geom: &BoxGeom) -> f64 {
    let mut s = skin;
    let l = geom.len();
    for a in 0..3 {
        if geom.periodic[a] {
            s = s.min(0.5 * l[a] - 2.0 * rmax);
        }
    }
    s.max(0.0)
}

impl NeighborList {
    /// An empty list with skin `skin` (m) for grains up to radius `rmax` (m); `history`: pairs
    /// carry a tangential history. The first [`NeighborList::rebuild`] fills it.
    pub fn new(skin: f64, rmax: f64, history: bool) -> Self {
        NeighborList {
            skin,
            history,
            cutoff: 2.0 * rmax + skin,
            ..Default::default()
        }
    }

    /// True when some grain moved more than half the skin since the last rebuild (or the
    /// positions are not finite, which the caller then reports).
    #[inline]
    pub fn needs_rebuild(&self, pos: &[[f64; 3]]) -> bool {
        if self.xref.len() != pos.len() {
            return true;
        }
        let trig = 0.25 * self.skin * self.skin;
        for (p, q) in pos.iter().zip(&self.xref) {
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if !(d2 <= trig) {
                return true;
            }
        }
        false
    }

    /// Rebuild from `pos` (already wrapped into the box on periodic axes), carrying over the
    /// history of pairs present before. `keep_history` false zeroes all history.
    ///
    /// The same as [`NeighborList::bin`], [`NeighborList::search`] over every grain and
    /// [`NeighborList::install`]; a caller with threads runs the search on ranges of grains
    /// in parallel and installs the segments in grain order, which gives the same list.
    pub fn rebuild(&mut self, pos: &[[f64; 3]], geom: &BoxGeom, keep_history: bool) {
        let grid = self.bin(pos, geom);
        let mut seg = std::mem::take(&mut self.spare);
        self.search(&grid, pos, 0..pos.len(), &mut seg);
        self.install(pos, std::slice::from_mut(&mut seg), keep_history);
        self.spare = seg;
    }

    /// First part of a rebuild: the grains binned into cells of at least the cutoff (only the
    /// region the grains occupy along non-periodic axes); returns the grid the search uses.
    pub fn bin(&mut self, pos: &[[f64; 3]], geom: &BoxGeom) -> Grid {
        let n = pos.len();
        let len = geom.len();
        let per = geom.periods();
        let cut = self.cutoff.max(1e-300);
        // bin only the region the grains occupy along non-periodic axes
        let mut blo = geom.lo;
        let mut blen = len;
        for a in 0..3 {
            if !geom.periodic[a] && n > 0 {
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for p in pos {
                    if p[a].is_finite() {
                        lo = lo.min(p[a]);
                        hi = hi.max(p[a]);
                    }
                }
                if lo <= hi {
                    blo[a] = lo;
                    blen[a] = (hi - lo).max(cut);
                }
            }
        }
        let mut nc = [1usize; 3];
        for a in 0..3 {
            nc[a] = ((blen[a] / cut).floor() as usize).clamp(1, 1 << 10);
        }
        // at most a few cells per grain; halving a count keeps cells larger than the cutoff
        let max_cells = (8 * n).max(64);
        while nc[0] * nc[1] * nc[2] > max_cells {
            let a = (0..3).max_by_key(|&a| nc[a]).unwrap_or(0);
            nc[a] = nc[a].div_ceil(2);
        }
        let mut table = [[0.0; 3]; 32];
        for (code, t) in table.iter_mut().enumerate().take(27) {
            let mut c = code;
            for v in t.iter_mut().zip(per) {
                *v.0 = match c % 3 {
                    1 => v.1,
                    2 => -v.1,
                    _ => 0.0,
                };
                c /= 3;
            }
        }
        self.shift_table = table;
        let grid = Grid {
            blo,
            blen,
            nc,
            per,
            periodic: geom.periodic,
        };
        let ncell = nc[0] * nc[1] * nc[2];
        self.cell_head.clear();
        self.cell_head.resize(ncell, -1);
        self.cell_next.clear();
        self.cell_next.resize(n, -1);
        // insert in reverse so each cell's chain runs in increasing index order
        for k in (0..n).rev() {
            let c = grid.flat(grid.cell_of(&pos[k]));
            self.cell_next[k] = self.cell_head[c];
            self.cell_head[c] = k as i32;
        }
        grid
    }

    /// Second part of a rebuild: the pairs `(i, j)`, `j > i`, of the grains `i` in `range`,
    /// in increasing `(i, j)` order, into `seg` (cleared first). Reads only the cells binned by
    /// [`NeighborList::bin`], so ranges can be searched at the same time.
    pub fn search(
        &self,
        grid: &Grid,
        pos: &[[f64; 3]],
        range: std::ops::Range<usize>,
        seg: &mut Segment,
    ) {
        let n = pos.len();
        let (nc, per) = (grid.nc, grid.per);
        let cutsq = self.cutoff * self.cutoff;
        let per_pair = self.radius.len() == n;
        // room for about as many pairs a grain as the last list had (at least 4)
        let room = (self.pairs.len() / n.max(1)).max(4) * range.len();
        seg.pairs.clear();
        seg.pairs.reserve(room);
        seg.shift.clear();
        seg.shift.reserve(room);
        seg.code.clear();
        seg.code.reserve(room);
        let js = &mut seg.js;
        let cells = &mut seg.cells;
        for i in range {
            let ci = grid.cell_of(&pos[i]);
            cells.clear();
            for dz in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let d = [dx, dy, dz];
                        let mut c = [0usize; 3];
                        let mut ok = true;
                        for a in 0..3 {
                            let v = ci[a] as i64 + d[a];
                            if v < 0 || v >= nc[a] as i64 {
                                if grid.periodic[a] {
                                    c[a] = v.rem_euclid(nc[a] as i64) as usize;
                                } else {
                                    ok = false;
                                }
                            } else {
                                c[a] = v as usize;
                            }
                        }
                        if ok {
                            let f = grid.flat(c);
                            if !cells.contains(&f) {
                                cells.push(f);
                            }
                        }
                    }
                }
            }
            js.clear();
            let pi = pos[i];
            for &c in cells.iter() {
                let mut j = self.cell_head[c];
                while j >= 0 {
                    let ju = j as usize;
                    if ju > i {
                        let pj = pos[ju];
                        let mut sh = [0.0; 3];
                        let mut code = 0u8;
                        let mut d2 = 0.0;
                        for a in 0..3 {
                            let mut d = pi[a] - pj[a];
                            if per[a] > 0.0 {
                                let digit = [1u8, 3, 9][a];
                                if d > 0.5 * per[a] {
                                    sh[a] = per[a];
                                    code += digit;
                                } else if d < -0.5 * per[a] {
                                    sh[a] = -per[a];
                                    code += 2 * digit;
                                }
                                d = pi[a] - (pj[a] + sh[a]);
                            }
                            d2 += d * d;
                        }
                        let lim = if per_pair {
                            let c = self.radius[i] + self.radius[ju] + self.skin;
                            c * c
                        } else {
                            cutsq
                        };
                        if d2 < lim {
                            js.push((j as u32, sh, code));
                        }
                    }
                    j = self.cell_next[ju];
                }
            }
            js.sort_unstable_by_key(|e| e.0);
            for &(j, sh, code) in js.iter() {
                seg.pairs.push([i as u32, j]);
                seg.shift.push(sh);
                seg.code.push(code);
            }
        }
    }

    /// Last part of a rebuild: the segments of [`NeighborList::search`] (ranges of grains in
    /// increasing order that together cover every grain) become the list, the history of every
    /// pair present before is carried over (`keep_history`; otherwise all zero), and `pos` becomes
    /// the reference positions. The segments' vectors are left holding other contents (their
    /// scratch space is kept for the next search).
    pub fn install(&mut self, pos: &[[f64; 3]], segs: &mut [Segment], keep_history: bool) {
        let new_len = segs.iter().map(|s| s.pairs.len()).sum();
        let mut new_pairs: Vec<[u32; 2]>;
        let mut new_shift: Vec<[f64; 3]>;
        let mut new_code: Vec<u8>;
        if let [one] = segs {
            new_pairs = std::mem::take(&mut one.pairs);
            new_shift = std::mem::take(&mut one.shift);
            new_code = std::mem::take(&mut one.code);
        } else {
            new_pairs = Vec::with_capacity(new_len);
            new_shift = Vec::with_capacity(new_len);
            new_code = Vec::with_capacity(new_len);
            for s in segs.iter() {
                new_pairs.extend_from_slice(&s.pairs);
                new_shift.extend_from_slice(&s.shift);
                new_code.extend_from_slice(&s.code);
            }
        }
        // carry the history over by merging the two sorted key lists
        let mut new_shear = if self.history {
            vec![[0.0; 3]; new_pairs.len()]
        } else {
            Vec::new()
        };
        if keep_history && !self.shear.is_empty() {
            let (mut a, mut b) = (0usize, 0usize);
            while a < self.pairs.len() && b < new_pairs.len() {
                let (ka, kb) = (self.pairs[a], new_pairs[b]);
                match ka.cmp(&kb) {
                    std::cmp::Ordering::Less => a += 1,
                    std::cmp::Ordering::Greater => b += 1,
                    std::cmp::Ordering::Equal => {
                        new_shear[b] = self.shear[a];
                        a += 1;
                        b += 1;
                    }
                }
            }
        }
        self.pairs = new_pairs;
        self.shift = new_shift;
        self.shift_code = new_code;
        self.shear = new_shear;
        self.xref.clear();
        self.xref.extend_from_slice(pos);
        self.rebuilds += 1;
    }

    /// Bytes held by the list.
    pub fn bytes(&self) -> usize {
        self.pairs.capacity() * 8
            + self.shift.capacity() * 24
            + self.shift_code.capacity()
            + self.shear.capacity() * 24
            + self.xref.capacity() * 24
            + self.cell_head.capacity() * 4
            + self.cell_next.capacity() * 4
    }
}
