//! The f64 reference evaluated at chosen output points only.
//!
//! A point of level `K` depends on a few points of level `K − 1` (the mask's
//! taps, plus the two end points behind each linear ghost), and so on down to
//! the input. This walks that dependency cone top-down to find the points
//! needed at each level, then evaluates them bottom-up with exactly the
//! operations and summation order of [`crate::reference`] (exponents
//! increasing, ghosts `f_0 − k(f_1 − f_0)` and `f_{n−1} + k(f_{n−1} − f_{n−2})`,
//! grids extended along the columns first), so its values equal the full
//! reference bit for bit at a cost proportional to the number of samples.

use crate::boundary::AxisStep;
use crate::plan::{CurvePlan, GridPlan};
use std::collections::{BTreeMap, BTreeSet};

/// Where an extended-input index comes from, in terms of real points.
#[derive(Debug, Clone, Copy)]
enum Ext {
    /// Real point `x`.
    Real(usize),
    /// The `k`-th ghost before the first point.
    Lo(usize),
    /// The `k`-th ghost after the last point.
    Hi(usize),
}

/// The extended index that exponent `l` reads for fine index `i`, if any.
fn ext_of(step: &AxisStep, r: i64, i: i64, l: i64) -> Option<Ext> {
    let d = i - l;
    if d.rem_euclid(r) != 0 {
        return None;
    }
    let j = d.div_euclid(r);
    if step.wraps() {
        return Some(Ext::Real(j.rem_euclid(step.n_in as i64) as usize));
    }
    let x = j - step.ghost_lo as i64;
    let n = step.n_in as i64;
    if step.ext == crate::boundary::Extension::Mirror && !(0..n).contains(&x) {
        return Some(Ext::Real(crate::boundary::mirror(x, n) as usize));
    }
    Some(if x < 0 {
        Ext::Lo((-x) as usize)
    } else if x >= n {
        Ext::Hi((x - (n - 1)) as usize)
    } else {
        Ext::Real(x as usize)
    })
}

fn deps(e: Ext, n: usize, out: &mut Vec<usize>) {
    match e {
        Ext::Real(x) => out.push(x),
        Ext::Lo(_) => out.extend([0, 1]),
        Ext::Hi(_) => out.extend([n - 1, n - 2]),
    }
}

/// The value at `e` from a lookup of real points (one component).
fn ext_value(e: Ext, n: usize, f: impl Fn(usize) -> f64) -> f64 {
    match e {
        Ext::Real(x) => f(x),
        Ext::Lo(k) => {
            let (f0, f1) = (f(0), f(1));
            f0 - k as f64 * (f1 - f0)
        }
        Ext::Hi(k) => {
            let (a, b) = (f(n - 1), f(n - 2));
            a + k as f64 * (a - b)
        }
    }
}

/// Reference values of a curve refinement at output points `points` (indices
/// into the last level), `dim` values each, in the order given.
pub fn curve_points(plan: &CurvePlan, input: &[f64], points: &[usize]) -> Vec<f64> {
    let d = plan.dim;
    let k = plan.steps.len();
    // need[l] = points of level l (0 = input) that level l + 1 reads.
    let mut need: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); k + 1];
    need[k] = points.iter().copied().collect();
    let mut tmp = Vec::new();
    for lev in (0..k).rev() {
        let (m, s) = (&plan.masks[lev], &plan.steps[lev]);
        let r = m.arity as i64;
        let mut set = BTreeSet::new();
        for &o in &need[lev + 1] {
            let i = s.first + o as i64;
            for t in 0..m.len() {
                if let Some(e) = ext_of(s, r, i, m.lo + t as i64) {
                    tmp.clear();
                    deps(e, s.n_in, &mut tmp);
                    set.extend(tmp.iter().copied());
                }
            }
        }
        need[lev] = set;
    }
    let mut vals: BTreeMap<usize, Vec<f64>> = need[0]
        .iter()
        .map(|&x| (x, input[x * d..(x + 1) * d].to_vec()))
        .collect();
    for lev in 0..k {
        let (m, s) = (&plan.masks[lev], &plan.steps[lev]);
        let r = m.arity as i64;
        let mut next = BTreeMap::new();
        for &o in &need[lev + 1] {
            let i = s.first + o as i64;
            let mut g = vec![0.0; d];
            for (t, &a) in m.coeffs.iter().enumerate() {
                if let Some(e) = ext_of(s, r, i, m.lo + t as i64) {
                    for (c, gc) in g.iter_mut().enumerate() {
                        *gc += a * ext_value(e, s.n_in, |x| vals[&x][c]);
                    }
                }
            }
            next.insert(o, g);
        }
        vals = next;
    }
    points.iter().flat_map(|p| vals[p].clone()).collect()
}

/// Reference values of a grid refinement at output points `points`
/// (`(row, col)` of the last level), `dim` values each, in the order given.
pub fn grid_points(
    plan: &GridPlan,
    input: &[f64],
    cols: usize,
    points: &[(usize, usize)],
) -> Vec<f64> {
    let d = plan.dim;
    let k = plan.steps.len();
    let mut need: Vec<BTreeSet<(usize, usize)>> = vec![BTreeSet::new(); k + 1];
    need[k] = points.iter().copied().collect();
    let (mut t1s, mut t2s) = (Vec::new(), Vec::new());
    for lev in (0..k).rev() {
        let (m, [s1, s2]) = (&plan.masks[lev], &plan.steps[lev]);
        let r = m.arity as i64;
        let mut set = BTreeSet::new();
        for &(o1, o2) in &need[lev + 1] {
            let (i1, i2) = (s1.first + o1 as i64, s2.first + o2 as i64);
            for t1 in 0..m.rows {
                let Some(e1) = ext_of(s1, r, i1, m.lo[0] + t1 as i64) else {
                    continue;
                };
                t1s.clear();
                deps(e1, s1.n_in, &mut t1s);
                for t2 in 0..m.cols {
                    let Some(e2) = ext_of(s2, r, i2, m.lo[1] + t2 as i64) else {
                        continue;
                    };
                    t2s.clear();
                    deps(e2, s2.n_in, &mut t2s);
                    for &a in &t1s {
                        for &b in &t2s {
                            set.insert((a, b));
                        }
                    }
                }
            }
        }
        need[lev] = set;
    }
    let mut vals: BTreeMap<(usize, usize), Vec<f64>> = need[0]
        .iter()
        .map(|&(a, b)| {
            let o = (a * cols + b) * d;
            ((a, b), input[o..o + d].to_vec())
        })
        .collect();
    for lev in 0..k {
        let (m, [s1, s2]) = (&plan.masks[lev], &plan.steps[lev]);
        let r = m.arity as i64;
        let mut next = BTreeMap::new();
        for &(o1, o2) in &need[lev + 1] {
            let (i1, i2) = (s1.first + o1 as i64, s2.first + o2 as i64);
            let mut g = vec![0.0; d];
            for t1 in 0..m.rows {
                let Some(e1) = ext_of(s1, r, i1, m.lo[0] + t1 as i64) else {
                    continue;
                };
                for t2 in 0..m.cols {
                    let Some(e2) = ext_of(s2, r, i2, m.lo[1] + t2 as i64) else {
                        continue;
                    };
                    let a = m.coeffs[t1 * m.cols + t2];
                    for (c, gc) in g.iter_mut().enumerate() {
                        // Columns first (each real row), then rows: the reference's order.
                        let w = |x1: usize| ext_value(e2, s2.n_in, |x2| vals[&(x1, x2)][c]);
                        *gc += a * ext_value(e1, s1.n_in, w);
                    }
                }
            }
            next.insert((o1, o2), g);
        }
        vals = next;
    }
    points.iter().flat_map(|p| vals[p].clone()).collect()
}
