//! Which output points the bench check samples, and why.
//!
//! Kernels go wrong where their index logic changes, not in the middle of
//! the output, so the points are chosen by structure first and at random
//! only on top:
//!
//! - **edge**: every point of the band at each end of each axis whose value
//!   reads wrapped or ghost inputs at some level ([`AxisGeom::band`]), each
//!   paired with a few points across the other axis, and the corners;
//! - **seam**: the points on either side of every place a backend cuts the
//!   output into independent pieces: the GPU's tiles (the tiler halves the
//!   output along an axis until a tile fits, so its cuts lie among those of
//!   2, 4, … 64 equal parts), the CPU's curve chunks
//!   ([`crate::cpu::CURVE_CHUNK_VALUES`]) and its column tiles
//!   ([`crate::cpu::GRID_TILE_VALUES`], cut within 32 bytes after each
//!   multiple), plus the crossings of the GPU's tile seams;
//! - **phase**: every phase (pair) of the composite step, i.e. every output
//!   index modulo the product of the levels' arities, at one interior place;
//! - **interior**: `random` points spread over the whole output by a fixed
//!   hash (the same on every run).
//!
//! A point is counted under the first of these kinds that chose it.

use super::workloads::noise;
use crate::cpu::{CURVE_CHUNK_VALUES, GRID_TILE_VALUES};
use serde::Serialize;
use std::collections::BTreeMap;

/// Why a point is sampled (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SampleKind {
    /// Within the boundary band of an axis.
    Edge,
    /// Beside a tile, chunk or band seam.
    Seam,
    /// One of every phase of the composite step.
    Phase,
    /// Spread at random over the output.
    Interior,
}

impl SampleKind {
    /// Its name in tables and JSON.
    pub fn name(self) -> &'static str {
        match self {
            SampleKind::Edge => "edge",
            SampleKind::Seam => "seam",
            SampleKind::Phase => "phase",
            SampleKind::Interior => "interior",
        }
    }
}

/// How many points of each kind a check samples.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct SampleCounts {
    /// Edge-band points.
    pub edge: usize,
    /// Seam points.
    pub seam: usize,
    /// Phase points.
    pub phase: usize,
    /// Random interior points.
    pub interior: usize,
}

impl SampleCounts {
    /// All points.
    pub fn total(&self) -> usize {
        self.edge + self.seam + self.phase + self.interior
    }
}

/// One output axis as the sampler sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AxisGeom {
    /// Output points along the axis.
    pub n: usize,
    /// Points at each end that read wrapped or ghost inputs at some level.
    pub band: usize,
    /// Phases of the composite step: the product of the levels' arities.
    pub phases: usize,
}

impl AxisGeom {
    /// The geometry of an axis refined by levels of `(arity, taps)` (first
    /// level first), ending with `n` points. A level-`k` output reads `taps`
    /// consecutive fine indices, i.e. `⌈taps / r⌉` inputs, and each of those
    /// spreads over `r` outputs of every later level, so the outputs touched
    /// by the first or last input of any level lie within
    /// `Σ_k taps_k · Π_{j>k} r_j` of an end; one whole period of phases is
    /// added on top.
    pub fn new(n: usize, levels: &[(usize, usize)]) -> Self {
        let mut band = 0usize;
        let mut phases = 1usize;
        for &(r, taps) in levels.iter().rev() {
            band = band.saturating_add(taps.saturating_mul(phases));
            phases = phases.saturating_mul(r);
        }
        AxisGeom {
            n,
            band: band.saturating_add(phases).min(n.div_ceil(2)),
            phases,
        }
    }

    /// Edge coordinates: both bands, whole.
    fn edges(&self) -> Vec<usize> {
        let mut v: Vec<usize> = (0..self.band).collect();
        v.extend(self.n.saturating_sub(self.band)..self.n);
        v
    }

    /// Cuts of the GPU tiler (`parts` = 2, 4, … 64 equal parts): the first
    /// index of each later part.
    fn tile_cuts(&self, max_parts: usize) -> Vec<usize> {
        let mut v = Vec::new();
        let mut parts = 2;
        while parts <= max_parts.min(self.n) {
            v.extend((1..parts).map(|k| k * self.n / parts));
            parts *= 2;
        }
        v
    }

    /// Seam coordinates along this axis for points of `dim` values;
    /// `cols` says whether it is the contiguous axis (where the CPU's curve
    /// chunks and column tiles lie).
    fn seams(&self, dim: usize, cols: bool, curve: bool) -> Vec<usize> {
        let mut v = Vec::new();
        for b in self.tile_cuts(64) {
            v.extend(b.saturating_sub(2)..(b + 2).min(self.n));
        }
        if curve {
            let chunk = (CURVE_CHUNK_VALUES / dim).max(self.phases.min(CURVE_CHUNK_VALUES));
            v.extend(seams_at(self.n, chunk, 1, 0));
        } else if cols {
            // Value offsets k·TILE … k·TILE + 8 (the 32-byte lead of f32),
            // at most 64 of the multiples, spread evenly.
            let width = self.n * dim;
            let count = width / GRID_TILE_VALUES;
            let step = count.div_ceil(64).max(1);
            for k in (1..=count).step_by(step) {
                let x0 = (k * GRID_TILE_VALUES).saturating_sub(1);
                let x1 = (k * GRID_TILE_VALUES + 8).min(width.saturating_sub(1));
                v.extend(x0 / dim..=x1 / dim);
            }
        }
        v.retain(|&x| x < self.n);
        v
    }

    /// Every phase once, at a place in the middle.
    fn phase_run(&self) -> Vec<usize> {
        let p = self.phases.min(self.n);
        let start = (self.n / 2 / p.max(1)) * p;
        let start = start.min(self.n - p);
        (start..start + p).collect()
    }
}

/// Indices on either side of every multiple of `every`, `before` before and
/// `after` after it (capped at 64 multiples, spread evenly).
fn seams_at(n: usize, every: usize, before: usize, after: usize) -> Vec<usize> {
    let count = n / every.max(1);
    let step = count.div_ceil(64).max(1);
    (1..=count)
        .step_by(step)
        .flat_map(|k| (k * every).saturating_sub(before)..=k * every + after)
        .filter(|&x| x < n)
        .collect()
}

/// The sampled points of one output, with the kind of each.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleSet {
    /// Output rows (1 for a curve).
    pub rows: usize,
    /// Output columns (points, for a curve).
    pub cols: usize,
    /// `(row, col)` of every point, in increasing order.
    pub points: Vec<(usize, usize)>,
    /// The kind of each point.
    pub kinds: Vec<SampleKind>,
}

impl SampleSet {
    /// How many points of each kind.
    pub fn counts(&self) -> SampleCounts {
        let mut c = SampleCounts::default();
        for k in &self.kinds {
            match k {
                SampleKind::Edge => c.edge += 1,
                SampleKind::Seam => c.seam += 1,
                SampleKind::Phase => c.phase += 1,
                SampleKind::Interior => c.interior += 1,
            }
        }
        c
    }

    /// The samples of a curve output along `axis`, `dim` values a point.
    pub fn curve(axis: AxisGeom, dim: usize, random: usize) -> Self {
        let mut m = Marks::default();
        m.add(SampleKind::Edge, axis.edges().into_iter().map(|x| (0, x)));
        m.add(
            SampleKind::Seam,
            axis.seams(dim, true, true).into_iter().map(|x| (0, x)),
        );
        m.add(
            SampleKind::Phase,
            axis.phase_run().into_iter().map(|x| (0, x)),
        );
        m.add(
            SampleKind::Interior,
            (0..random as u64).map(|i| (0, spread(i, 1, axis.n))),
        );
        m.finish(1, axis.n)
    }

    /// The samples of a grid output (`rows` along axis 0, `cols` along axis 1).
    pub fn grid(rows: AxisGeom, cols: AxisGeom, dim: usize, random: usize) -> Self {
        let (nr, nc) = (rows.n, cols.n);
        let mut salt = 100u64;
        let mut across = |n: usize| {
            salt += 3;
            [0, n - 1, spread(salt, 2, n), spread(salt, 3, n)]
        };
        let mut m = Marks::default();
        // Edge bands: every row of the top and bottom bands and every column
        // of the left and right bands, each at both ends and two random
        // places across, plus the four corner squares (6 × 6 each).
        let (er, ec) = (rows.edges(), cols.edges());
        let mut edge = Vec::new();
        for &i in &er {
            edge.extend(across(nc).map(|j| (i, j)));
        }
        for &j in &ec {
            edge.extend(across(nr).map(|i| (i, j)));
        }
        let corner = |a: &AxisGeom| {
            let k = a.band.min(6);
            (0..k).chain(a.n - k..a.n).collect::<Vec<_>>()
        };
        for &i in &corner(&rows) {
            edge.extend(corner(&cols).into_iter().map(|j| (i, j)));
        }
        m.add(SampleKind::Edge, edge);
        // Seams: each seam row and column at two random places across, and
        // the crossings of the GPU's cuts up to 8 × 8 tiles.
        let mut seam = Vec::new();
        for i in rows.seams(dim, false, false) {
            seam.extend(across(nc)[2..].iter().map(|&j| (i, j)));
        }
        for j in cols.seams(dim, true, false) {
            seam.extend(across(nr)[2..].iter().map(|&i| (i, j)));
        }
        let cross = |a: &AxisGeom| -> Vec<usize> {
            a.tile_cuts(8)
                .into_iter()
                .flat_map(|b| [b - 1, b])
                .collect()
        };
        for i in cross(&rows) {
            seam.extend(cross(&cols).into_iter().map(|j| (i, j)));
        }
        m.add(SampleKind::Seam, seam);
        let pc = cols.phase_run();
        m.add(
            SampleKind::Phase,
            rows.phase_run()
                .into_iter()
                .flat_map(|i| pc.iter().map(move |&j| (i, j))),
        );
        m.add(
            SampleKind::Interior,
            (0..random as u64).map(|i| (spread(2 * i, 4, nr), spread(2 * i + 1, 4, nc))),
        );
        m.finish(nr, nc)
    }
}

/// A deterministic point of `0..n` for draw `i` of stream `salt`.
fn spread(i: u64, salt: u64, n: usize) -> usize {
    let u = (noise(i.wrapping_mul(7).wrapping_add(salt << 40).wrapping_add(17)) + 1.0) * 0.5;
    ((u * n as f64) as usize).min(n - 1)
}

/// Points collected kind by kind; the first kind to mark a point keeps it.
#[derive(Default)]
struct Marks(BTreeMap<(usize, usize), SampleKind>);

impl Marks {
    fn add(&mut self, kind: SampleKind, pts: impl IntoIterator<Item = (usize, usize)>) {
        for p in pts {
            self.0.entry(p).or_insert(kind);
        }
    }

    fn finish(self, rows: usize, cols: usize) -> SampleSet {
        let (points, kinds) = self
            .0
            .into_iter()
            .filter(|&((i, j), _)| i < rows && j < cols)
            .unzip();
        SampleSet {
            rows,
            cols,
            points,
            kinds,
        }
    }
}
