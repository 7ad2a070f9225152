//! The f64 CPU reference refiner: the oracle every faster path is tested against.
//!
//! Plain loops, written to be read beside the WGSL kernels. One step computes,
//! for each kept fine index `i` (of the ghost-extended input),
//! `g_i = Σ_l a_l f_{(i − l)/r}` over `l ≡ i (mod r)`, `l` increasing — the
//! summation order of the golden files, so binary results match them bit for bit.

use crate::boundary::{extend_linear, AxisStep};
use crate::data::{Curve, Grid};
use crate::error::Result;
use crate::mask::{Mask1, Mask2};
use crate::plan::{plan_curve, plan_grid};
use crate::scheme::Scheme;
use crate::Boundary;

/// The input index that exponent `l` reads for fine index `i`, or `None` when
/// `l ≢ i (mod r)`. Wraps modulo `n` when `wrap`.
fn source(i: i64, l: i64, r: i64, n: usize, wrap: bool) -> Option<usize> {
    let d = i - l;
    if d.rem_euclid(r) != 0 {
        return None;
    }
    let j = d.div_euclid(r);
    if wrap {
        Some(j.rem_euclid(n as i64) as usize)
    } else {
        debug_assert!(
            j >= 0 && (j as usize) < n,
            "plan let a stencil leave the input"
        );
        Some(j as usize)
    }
}

/// One 1D step of `dim`-component points `f` (not yet extended) by `mask` as `step` says.
pub fn step_curve(f: &[f64], dim: usize, mask: &Mask1, step: &AxisStep) -> Vec<f64> {
    let ext = if step.ghost_lo + step.ghost_hi > 0 {
        extend_linear(f, dim, step.ghost_lo, step.ghost_hi)
    } else {
        f.to_vec()
    };
    let n = step.n_ext();
    let r = mask.arity as i64;
    let mut out = vec![0.0; step.n_out * dim];
    for k in 0..step.n_out {
        let i = step.first + k as i64;
        let g = &mut out[k * dim..(k + 1) * dim];
        for (t, &a) in mask.coeffs.iter().enumerate() {
            let l = mask.lo + t as i64;
            if let Some(j) = source(i, l, r, n, step.wrap) {
                for c in 0..dim {
                    g[c] += a * ext[j * dim + c];
                }
            }
        }
    }
    out
}

/// Extends a grid by ghost rows and columns (linear along each axis in turn).
fn extend_grid(f: &[f64], cols: usize, dim: usize, s: &[AxisStep; 2]) -> Vec<f64> {
    let rows = f.len() / (cols * dim);
    let [sr, sc] = s;
    let mut wide = Vec::with_capacity(rows * sc.n_ext() * dim);
    for row in f.chunks(cols * dim) {
        if sc.ghost_lo + sc.ghost_hi > 0 {
            wide.extend(extend_linear(row, dim, sc.ghost_lo, sc.ghost_hi));
        } else {
            wide.extend_from_slice(row);
        }
    }
    if sr.ghost_lo + sr.ghost_hi > 0 {
        extend_linear(&wide, sc.n_ext() * dim, sr.ghost_lo, sr.ghost_hi)
    } else {
        wide
    }
}

/// One 2D step of a row-major grid `f` with `cols` columns by a general 2D mask.
pub fn step_grid(
    f: &[f64],
    cols: usize,
    dim: usize,
    mask: &Mask2,
    steps: &[AxisStep; 2],
) -> Vec<f64> {
    let ext = extend_grid(f, cols, dim, steps);
    let [sr, sc] = steps;
    let (nr, nc) = (sr.n_ext(), sc.n_ext());
    let r = mask.arity as i64;
    let mut out = vec![0.0; sr.n_out * sc.n_out * dim];
    for k1 in 0..sr.n_out {
        let i1 = sr.first + k1 as i64;
        for k2 in 0..sc.n_out {
            let i2 = sc.first + k2 as i64;
            let o = (k1 * sc.n_out + k2) * dim;
            for t1 in 0..mask.rows {
                let Some(j1) = source(i1, mask.lo[0] + t1 as i64, r, nr, sr.wrap) else {
                    continue;
                };
                for t2 in 0..mask.cols {
                    let Some(j2) = source(i2, mask.lo[1] + t2 as i64, r, nc, sc.wrap) else {
                        continue;
                    };
                    let a = mask.coeffs[t1 * mask.cols + t2];
                    let src = (j1 * nc + j2) * dim;
                    for c in 0..dim {
                        out[o + c] += a * ext[src + c];
                    }
                }
            }
        }
    }
    out
}

/// Refines a curve by `levels` levels; returns every level `1..=levels`.
pub fn refine_curve_levels(
    curve: &Curve,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
) -> Result<Vec<Curve>> {
    let plan = plan_curve(curve.len(), curve.dim, scheme, levels, boundary)?;
    let mut cur = curve.data.clone();
    let mut out = Vec::with_capacity(levels);
    for (mask, step) in plan.masks.iter().zip(&plan.steps) {
        cur = step_curve(&cur, curve.dim, mask, step);
        out.push(Curve {
            dim: curve.dim,
            data: cur.clone(),
        });
    }
    Ok(out)
}

/// Refines a curve by `levels` levels; returns the last (the input when `levels = 0`).
pub fn refine_curve(
    curve: &Curve,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
) -> Result<Curve> {
    let plan = plan_curve(curve.len(), curve.dim, scheme, levels, boundary)?;
    let mut cur = curve.data.clone();
    for (mask, step) in plan.masks.iter().zip(&plan.steps) {
        cur = step_curve(&cur, curve.dim, mask, step);
    }
    Ok(Curve {
        dim: curve.dim,
        data: cur,
    })
}

fn grid_steps(
    grid: &Grid,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    mut each: impl FnMut(&Grid),
) -> Result<Grid> {
    let plan = plan_grid(grid.rows, grid.cols, grid.dim, scheme, levels, boundary)?;
    let mut cur = grid.clone();
    for (mask, steps) in plan.masks.iter().zip(&plan.steps) {
        cur = Grid {
            rows: steps[0].n_out,
            cols: steps[1].n_out,
            dim: grid.dim,
            data: step_grid(&cur.data, cur.cols, grid.dim, mask, steps),
        };
        each(&cur);
    }
    Ok(cur)
}

/// Refines a grid by `levels` levels with the scheme's full 2D masks; returns
/// every level `1..=levels`.
pub fn refine_grid_levels(
    grid: &Grid,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
) -> Result<Vec<Grid>> {
    let mut out = Vec::with_capacity(levels);
    grid_steps(grid, scheme, levels, boundary, |g| out.push(g.clone()))?;
    Ok(out)
}

/// Refines a grid by `levels` levels; returns the last.
pub fn refine_grid(
    grid: &Grid,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
) -> Result<Grid> {
    grid_steps(grid, scheme, levels, boundary, |_| {})
}
