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
    /// Per-grain lists of pair indices (CSR), for the threaded gather.
    pub csr_start: Vec<u32>,
    /// Pair indices of the CSR lists (grain `k`'s are `csr_pair[csr_start[k]..csr_start[k + 1]]`).
    pub csr_pair: Vec<u32>,
    cell_head: Vec<i32>,
    cell_next: Vec<i32>,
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
    pub fn rebuild(&mut self, pos: &[[f64; 3]], geom: &BoxGeom, keep_history: bool) {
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
        let (blo, blen) = (blo, blen);
        let ncell = nc[0] * nc[1] * nc[2];
        let cell_of = |p: &[f64; 3]| -> [usize; 3] {
            let mut c = [0usize; 3];
            for a in 0..3 {
                let f = ((p[a] - blo[a]) / blen[a] * nc[a] as f64).floor();
                c[a] = if f.is_finite() {
                    (f.max(0.0) as usize).min(nc[a] - 1)
                } else {
                    0
                };
            }
            c
        };
        self.cell_head.clear();
        self.cell_head.resize(ncell, -1);
        self.cell_next.clear();
        self.cell_next.resize(n, -1);
        let flat = |c: [usize; 3]| (c[2] * nc[1] + c[1]) * nc[0] + c[0];
        // insert in reverse so each cell's chain runs in increasing index order
        for k in (0..n).rev() {
            let c = flat(cell_of(&pos[k]));
            self.cell_next[k] = self.cell_head[c];
            self.cell_head[c] = k as i32;
        }
        let cutsq = self.cutoff * self.cutoff;
        let per_pair = self.radius.len() == n;
        let mut new_pairs: Vec<[u32; 2]> = Vec::with_capacity(self.pairs.len().max(4 * n));
        let mut new_shift: Vec<[f64; 3]> = Vec::with_capacity(new_pairs.capacity());
        let mut new_code: Vec<u8> = Vec::with_capacity(new_pairs.capacity());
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
        let mut js: Vec<(u32, [f64; 3], u8)> = Vec::with_capacity(64);
        let mut cells: Vec<usize> = Vec::with_capacity(27);
        for i in 0..n {
            let ci = cell_of(&pos[i]);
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
                                if geom.periodic[a] {
                                    c[a] = v.rem_euclid(nc[a] as i64) as usize;
                                } else {
                                    ok = false;
                                }
                            } else {
                                c[a] = v as usize;
                            }
                        }
                        if ok {
                            let f = flat(c);
                            if !cells.contains(&f) {
                                cells.push(f);
                            }
                        }
                    }
                }
            }
            js.clear();
            let pi = pos[i];
            for &c in &cells {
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
            for &(j, sh, code) in &js {
                new_pairs.push([i as u32, j]);
                new_shift.push(sh);
                new_code.push(code);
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
        self.shift_table = table;
        self.shear = new_shear;
        self.xref.clear();
        self.xref.extend_from_slice(pos);
        self.rebuilds += 1;
        self.build_csr(n);
    }

    fn build_csr(&mut self, n: usize) {
        let mut count = vec![0u32; n + 1];
        for p in &self.pairs {
            count[p[0] as usize + 1] += 1;
            count[p[1] as usize + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        let mut fill = count.clone();
        let mut list = vec![0u32; 2 * self.pairs.len()];
        // pair indices are visited in increasing order, so each grain's list is sorted
        for (pidx, p) in self.pairs.iter().enumerate() {
            for &g in p {
                let g = g as usize;
                list[fill[g] as usize] = pidx as u32;
                fill[g] += 1;
            }
        }
        self.csr_start = count;
        self.csr_pair = list;
    }

    /// Bytes held by the list.
    pub fn bytes(&self) -> usize {
        self.pairs.capacity() * 8
            + self.shift.capacity() * 24
            + self.shift_code.capacity()
            + self.shear.capacity() * 24
            + self.xref.capacity() * 24
            + self.csr_start.capacity() * 4
            + self.csr_pair.capacity() * 4
            + self.cell_head.capacity() * 4
            + self.cell_next.capacity() * 4
    }
}
