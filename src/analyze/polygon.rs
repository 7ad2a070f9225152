//! A rigorous lower bound on the Hölder exponent from an invariant polygon
//! (an extremal norm in the manner of Guglielmi and Protasov) when the
//! transition matrices are 2×2.
//!
//! If every `A_i = T_i / c` maps a centrally symmetric convex polygon `P`
//! (full-dimensional) into itself, then `‖A_w‖_P ≤ 1` for every product, so
//! the joint spectral radius is at most `c` and `s ≥ −log_r c`. The polygon
//! is built from a start vector by adding the images `A_i x` of its vertices
//! that fall outside `conv(±V)`, until every image of every vertex lies
//! inside (the polygon closes) or a size cap is reached. Everything is exact
//! rational arithmetic: the inclusion tests are signs of exact cross
//! products, so a closed polygon is a proof. With `c` a little above the
//! spectral radius of the best product, the polygon closes whenever that
//! product is spectrum-maximizing, and the bound is within a relative
//! `c/ρ − 1` of the truth.

use super::rigor::Q;
use num_traits::{Signed, Zero};

/// The most vertices (with their opposites) a polygon may have.
pub const MAX_VERTICES: usize = 64;

/// The largest numerator or denominator, in bits, of a vertex coordinate.
const MAX_BITS: u64 = 4096;

type P = [Q; 2];

fn cross(o: &P, a: &P, b: &P) -> Q {
    (&a[0] - &o[0]) * (&b[1] - &o[1]) - (&a[1] - &o[1]) * (&b[0] - &o[0])
}

/// The convex hull of `pts` in counter-clockwise order (Andrew's monotone
/// chain, collinear points dropped).
fn hull(pts: &[P]) -> Vec<P> {
    let mut p = pts.to_vec();
    p.sort_by(|a, b| a[0].cmp(&b[0]).then(a[1].cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut h: Vec<P> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &P>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for q in iter {
            while h.len() >= start + 2 && !cross(&h[h.len() - 2], &h[h.len() - 1], q).is_positive()
            {
                h.pop();
            }
            h.push(q.clone());
        }
        h.pop();
    }
    h
}

/// Whether `y` lies in the convex polygon `h` (counter-clockwise, at least
/// three vertices), boundary included.
fn inside(h: &[P], y: &P) -> bool {
    h.len() >= 3 && (0..h.len()).all(|i| !cross(&h[i], &h[(i + 1) % h.len()], y).is_negative())
}

fn apply(t: &[[Q; 2]; 2], x: &P) -> P {
    [
        &t[0][0] * &x[0] + &t[0][1] * &x[1],
        &t[1][0] * &x[0] + &t[1][1] * &x[1],
    ]
}

fn small(x: &P) -> bool {
    x.iter()
        .all(|v| v.numer().bits() <= MAX_BITS && v.denom().bits() <= MAX_BITS)
}

/// Builds an invariant polygon of the matrices `a` (already divided by c)
/// from the vectors `starts`; returns its vertices (one of each opposite
/// pair) when it closes within [`MAX_VERTICES`]. Only the final check (every
/// image of every vertex inside the final polygon, which is
/// full-dimensional) makes the result a proof; the search before it only
/// proposes vertices.
pub fn invariant_polygon(a: &[[[Q; 2]; 2]], starts: &[P]) -> Option<Vec<P>> {
    if starts.is_empty() || starts.iter().any(|s| s.iter().all(Zero::is_zero)) {
        return None;
    }
    let neg = |x: &P| [-x[0].clone(), -x[1].clone()];
    let mut v: Vec<P> = starts.to_vec();
    let mut queue: Vec<P> = starts.to_vec();
    while let Some(x) = queue.pop() {
        for t in a {
            let y = apply(t, &x);
            let mut pts: Vec<P> = v.iter().flat_map(|p| [p.clone(), neg(p)]).collect();
            let h = hull(&pts);
            let on_segment = h.len() < 3 && {
                // Degenerate (a segment through 0): y inside iff on it.
                let s = &v[0];
                cross(&[Q::zero(), Q::zero()], s, &y).is_zero()
                    && [0, 1].iter().all(|&k| {
                        s[k].is_zero() || (&y[k] / &s[k]).abs() <= Q::from_integer(1.into())
                    })
            };
            if on_segment || inside(&h, &y) {
                continue;
            }
            if !small(&y) || v.len() >= MAX_VERTICES {
                return None;
            }
            pts.push(y.clone());
            v.push(y.clone());
            queue.push(y);
        }
    }
    // Closed: check the claim once more from scratch (every vertex's images
    // inside the final polygon), and that it is full-dimensional.
    let pts: Vec<P> = v.iter().flat_map(|p| [p.clone(), neg(p)]).collect();
    let h = hull(&pts);
    let ok = h.len() >= 3 && v.iter().all(|x| a.iter().all(|t| inside(&h, &apply(t, x))));
    ok.then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rational::frac;

    fn m(e: [[i64; 2]; 2], den: i64) -> [[Q; 2]; 2] {
        [
            [frac(e[0][0], den), frac(e[0][1], den)],
            [frac(e[1][0], den), frac(e[1][1], den)],
        ]
    }

    /// A rotation by 90° has JSR 1: scaled by 1 it keeps the square
    /// conv(±e1, ±e2) (worked by hand: e1 ↦ e2 ↦ −e1), scaled by 3/4 too (a
    /// contraction); scaled by 2 (JSR 2) no polygon closes.
    #[test]
    fn rotation_and_scaling() {
        let start = [[frac(1, 1), frac(0, 1)]];
        let rot = m([[0, -1], [1, 0]], 1);
        let v = invariant_polygon(&[rot], &start).expect("the square closes");
        assert_eq!(v.len(), 2);
        assert!(invariant_polygon(&[m([[0, -3], [3, 0]], 4)], &start).is_some());
        assert!(invariant_polygon(&[m([[0, -2], [2, 0]], 1)], &start).is_none());
    }

    /// diag(1, 1/2) and diag(1/2, 1) have JSR 1 and keep the square
    /// conv(±e1, ±e2) (each maps e1 and e2 to multiples of themselves of
    /// size ≤ 1); scaled by 3/2 (JSR 3/2) nothing closes.
    #[test]
    fn two_matrices() {
        let a = m([[2, 0], [0, 1]], 2);
        let b = m([[1, 0], [0, 2]], 2);
        let start = [[frac(1, 1), frac(0, 1)], [frac(0, 1), frac(1, 1)]];
        assert_eq!(
            invariant_polygon(&[a.clone(), b.clone()], &start).map(|v| v.len()),
            Some(2)
        );
        // Scaled up by 3/2 the JSR is 3/2 > 1: nothing closes.
        let up = |t: &[[Q; 2]; 2]| {
            let s = frac(3, 2);
            [
                [&t[0][0] * &s, &t[0][1] * &s],
                [&t[1][0] * &s, &t[1][1] * &s],
            ]
        };
        assert!(invariant_polygon(&[up(&a), up(&b)], &start).is_none());
    }
}
