//! Low-rank 2D masks: a non-separable mask written as a short sum of
//! separable terms `a(z1, z2) = Σ_k u_k(z1)·v_k(z2)`.
//!
//! The coefficient matrix of a mask (rows: exponents of `z1`, columns: of
//! `z2`) has rank k exactly when the mask is a sum of k outer products and
//! no fewer, so a rank-revealing factorisation of that matrix gives the
//! terms. We use the SVD (nalgebra's `DMatrix::svd`): the singular values
//! above [`RANK_TOL`] times the largest are kept, and term k is
//! `√σ_k·U_k ⊗ √σ_k·V_k` (the square root on both sides keeps the two
//! factors of one term the same size, so neither is rounded to f32 at a
//! magnitude far from the mask's). The SVD is only a proposal: the sum of
//! the kept terms is then checked entry by entry against the mask with the
//! tolerance the separable path uses for rank-1 factors
//! ([`terms_match`]: [`FACTOR_TOL`] times `max(1, max |a|)`); a mask it
//! does not reproduce is reported high-rank, never approximated.
//!
//! The terms are not unique: any basis of the matrix's column space will do.
//! For ranks up to 3 a short search looks for a basis with more zero
//! coefficients on axis 0 (each is a multiply-add per output that the fast
//! CPU backend's output pass skips) whose rounding is not much worse than
//! the SVD's, and uses it where it finds one (W6: 4 and 6 weighted rows per
//! output of its two phases instead of the SVD's 8 and 6; see
//! `sparse_terms`).
//!
//! Every term spans the mask's whole box (`lo`, rows × cols), so all terms of
//! one mask share one window per axis and the backends run them with one
//! padding and one index bookkeeping ([`crate::fuse::Stencil2::LowRank`]).

use crate::mask::{Mask1, Mask2, FACTOR_TOL};

/// Singular values at or below `RANK_TOL · σ_max` are dropped. Chosen near
/// f64 rounding (an SVD of an exactly rank-k matrix of side ≤ ~1000 leaves
/// its zero singular values around `1e-16·σ_max`), so a kept term is a real
/// part of the mask and the f64 backends stay within their `1e-12` bound of
/// the reference; what is dropped must still pass [`terms_match`].
pub const RANK_TOL: f64 = 1e-12;

/// Most terms a low-rank pass may have: beyond this the k row-and-column
/// passes cost more than the general 2D kernel on any mask the planner meets.
pub const MAX_TERMS: usize = 8;

/// Largest side (rows or columns) of a mask whose rank is computed: the SVD
/// is cubic in the side, and the planner tries it on fused composites, so a
/// bigger mask is treated as high-rank (it would not fit the separable
/// windows' limits of the fast backends anyway).
pub const MAX_SIDE: usize = 256;

/// The separable terms `(u_k, v_k)` of a low-rank mask.
pub type Terms = Vec<(Mask1, Mask1)>;

/// Whether `Σ_k u_k ⊗ v_k` reproduces `mask`: same arity and box for every
/// term, every entry within `FACTOR_TOL · max(1, max |a|)` (the tolerance
/// of the separable path's rank-1 check). An empty sum matches nothing.
pub fn terms_match(mask: &Mask2, terms: &[(Mask1, Mask1)]) -> bool {
    let same_box = |u: &Mask1, v: &Mask1| {
        u.arity == mask.arity
            && v.arity == mask.arity
            && u.coeffs.len() == mask.rows
            && v.coeffs.len() == mask.cols
            && [u.lo, v.lo] == mask.lo
    };
    if terms.is_empty() || !terms.iter().all(|(u, v)| same_box(u, v)) {
        return false;
    }
    // Once, not per entry.
    let tol = FACTOR_TOL * mask.max_abs().max(1.0);
    mask.coeffs
        .chunks(mask.cols.max(1))
        .enumerate()
        .all(|(i, row)| {
            row.iter().enumerate().all(|(j, a)| {
                let s: f64 = terms.iter().map(|(u, v)| u.coeffs[i] * v.coeffs[j]).sum();
                (a - s).abs() <= tol
            })
        })
}

/// The numerical rank of `mask`'s coefficient matrix: singular values above
/// [`RANK_TOL`] times the largest (0 for the zero mask). `None` for a mask
/// over [`MAX_SIDE`] on a side.
pub fn numerical_rank(mask: &Mask2) -> Option<usize> {
    singular(mask).map(|(s, _, _)| s.len())
}

/// Singular values with their left and right singular vectors.
type Triples = (Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>);

/// The kept singular triples of `mask`, largest first: `(σ, U columns, V rows)`.
fn singular(mask: &Mask2) -> Option<Triples> {
    if mask.rows > MAX_SIDE || mask.cols > MAX_SIDE || mask.rows == 0 || mask.cols == 0 {
        return None;
    }
    let m = nalgebra::DMatrix::from_row_slice(mask.rows, mask.cols, &mask.coeffs);
    let svd = m.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let top = order.first().map_or(0.0, |&i| svd.singular_values[i]);
    if !top.is_finite() || top == 0.0 {
        return Some((Vec::new(), Vec::new(), Vec::new()));
    }
    let kept: Vec<usize> = order
        .into_iter()
        .filter(|&i| svd.singular_values[i] > RANK_TOL * top)
        .collect();
    Some((
        kept.iter().map(|&i| svd.singular_values[i]).collect(),
        kept.iter()
            .map(|&i| u.column(i).iter().copied().collect())
            .collect(),
        kept.iter()
            .map(|&i| vt.row(i).iter().copied().collect())
            .collect(),
    ))
}

/// The separable terms of `mask` when its rank is at most `max_terms`: at
/// most `max_terms` pairs `(u_k, v_k)` (axis 0, axis 1), each spanning the
/// mask's box, whose sum reproduces the mask ([`terms_match`]). `None` when
/// the mask is high-rank (more terms, full rank — `min(rows, cols)` terms,
/// a reconstruction that fails the check, or a side over [`MAX_SIDE`]) or
/// zero.
///
/// The terms are the SVD's, largest first, unless a basis with more zero
/// axis-0 coefficients is found (ranks up to 3, see the module's
/// documentation; W6's are); either way each
/// `u_k`'s largest-magnitude coefficient is positive and the same mask always
/// gives the same terms.
pub fn low_rank_terms(mask: &Mask2, max_terms: usize) -> Option<Terms> {
    let (s, us, vs) = singular(mask)?;
    // Full rank is not low rank: its terms would just be its rows (or
    // columns) as outer products, for which the general kernel is made.
    if s.is_empty() || s.len() > max_terms || s.len() >= mask.rows.min(mask.cols) {
        return None;
    }
    let svd_terms: Terms = s
        .iter()
        .zip(us.iter().zip(&vs))
        .map(|(&sigma, (u, v))| {
            let k = sigma.sqrt().copysign(largest(u));
            // `k` on both sides: the signs cancel, the sizes balance.
            term(mask, u.iter().map(|x| x * k), v.iter().map(|x| x * k))
        })
        .collect();
    // A sparse basis may cancel where the SVD's does not; rounding grows
    // with the terms' absolute mass, so it must not be much larger.
    let max_mass = MAX_MASS_GROWTH * abs_mass(&svd_terms);
    let sparse = sparse_terms(mask, &us, max_mass).filter(|t| terms_match(mask, t));
    if let Some(t) = sparse {
        return Some(t);
    }
    terms_match(mask, &svd_terms).then_some(svd_terms)
}

/// How much larger than the SVD terms' [`abs_mass`] a sparse basis's may
/// be: the f32 rounding of a pass grows with it (the SVD's orthogonal basis
/// is the best conditioned there is).
const MAX_MASS_GROWTH: f64 = 1.5;

/// `Σ_k ‖u_k‖₁·‖v_k‖₁`: what bounds the rounding of running the terms, as
/// `Σ|a|` does for the mask itself.
fn abs_mass(terms: &[(Mask1, Mask1)]) -> f64 {
    let l1 = |m: &Mask1| m.coeffs.iter().map(|x| x.abs()).sum::<f64>();
    terms.iter().map(|(u, v)| l1(u) * l1(v)).sum()
}

/// The coefficient of largest magnitude (0 for none).
fn largest(x: &[f64]) -> f64 {
    x.iter()
        .copied()
        .fold(0.0f64, |a, x| if x.abs() > a.abs() { x } else { a })
}

/// One term on `mask`'s box.
fn term(
    mask: &Mask2,
    u: impl Iterator<Item = f64>,
    v: impl Iterator<Item = f64>,
) -> (Mask1, Mask1) {
    let line = |lo, c: Vec<f64>| Mask1 {
        arity: mask.arity,
        lo,
        coeffs: c,
    };
    (line(mask.lo[0], u.collect()), line(mask.lo[1], v.collect()))
}

/// Axis-0 sides (rows) up to which [`sparse_terms`] searches: it runs in
/// every plan, on fused composites too (up to `C(32, 2)` patterns).
const SPARSE_MAX_ROWS: usize = 32;
/// Ranks up to which [`sparse_terms`] searches (its null vectors are
/// closed-form cross products up to 3).
const SPARSE_MAX_RANK: usize = 3;
/// The sparsest distinct candidates [`sparse_terms`] combines, k at a time
/// (at most `C(12, 3) = 220` least-squares solves).
const SPARSE_CANDIDATES: usize = 12;
/// An entry at or below this times a candidate's largest is an exact zero.
const ZERO_TOL: f64 = 1e-13;

/// The same mask as terms whose axis-0 factors have as many zero
/// coefficients as a short search finds, or `None` where it finds none
/// sparser than the SVD's.
///
/// Why: the terms of a rank-k mask are not unique — any basis of the
/// column space of its coefficient matrix will do, the axis-1 factors
/// following from it — and the SVD's basis is dense, while a zero in an
/// axis-0 factor is a multiply-add per output the fast CPU backend's output
/// pass skips ([`crate::cpu`]). W6, `(p(z1)p(z2) + s(z1)s(z2))/2` with `s`
/// two zeros shorter than `p`: the SVD gives two dense 7-tap factors (8
/// weighted rows per output of the even phase, 6 of the odd); this gives `s`
/// and `p` minus the multiple of `s` that vanishes at the third and fifth
/// coefficients (4 weighted rows per output of the even phase, 6 of the
/// odd).
///
/// How: every vector of the k-dimensional column space that vanishes at a
/// chosen k − 1 positions (the null vector of those rows of the basis; every
/// choice of positions) is a candidate, its
/// near-zero entries ([`ZERO_TOL`]) made exact zeros; of every k of the
/// [`SPARSE_CANDIDATES`] sparsest that are independent, with the axis-1
/// factors the least-squares solution of `U·W = M`, the one with the fewest
/// nonzeros wins (then the least [`abs_mass`]), among those whose mass is at
/// most `max_mass`. The caller checks the result entry by entry
/// ([`terms_match`]), as it does the SVD's.
fn sparse_terms(mask: &Mask2, us: &[Vec<f64>], max_mass: f64) -> Option<Terms> {
    use nalgebra::DMatrix;
    let (n, k) = (mask.rows, us.len());
    if !(2..=SPARSE_MAX_RANK).contains(&k) || n > SPARSE_MAX_ROWS {
        return None;
    }
    let basis = DMatrix::from_fn(n, k, |i, j| us[j][i]);
    let nnz = |x: &[f64]| x.iter().filter(|&&v| v != 0.0).count();
    let cleaned = |x: Vec<f64>| -> Vec<f64> {
        let top = largest(&x).abs();
        x.into_iter()
            .map(|v| if v.abs() <= ZERO_TOL * top { 0.0 } else { v })
            .collect()
    };
    let mut cands: Vec<Vec<f64>> = us.iter().map(|u| cleaned(u.clone())).collect();
    let mut pos: Vec<usize> = (0..k - 1).collect();
    loop {
        // The null vector of the rows `pos` of the basis, by cofactors
        // (`k − 1 ≤ 2` rows: the cross product's 2D and 3D forms).
        let e = |i: usize, j: usize| basis[(pos[i], j)];
        let c: Vec<f64> = if k == 2 {
            vec![e(0, 1), -e(0, 0)]
        } else {
            vec![
                e(0, 1) * e(1, 2) - e(0, 2) * e(1, 1),
                e(0, 2) * e(1, 0) - e(0, 0) * e(1, 2),
                e(0, 0) * e(1, 1) - e(0, 1) * e(1, 0),
            ]
        };
        let x = &basis * nalgebra::DVector::from_vec(c);
        cands.push(cleaned(x.iter().copied().collect()));
        // The next k − 1 positions in lexicographic order.
        let Some(i) = (0..k - 1).rev().find(|&i| pos[i] < n - (k - 1) + i) else {
            break;
        };
        pos[i] += 1;
        for j in i + 1..k - 1 {
            pos[j] = pos[j - 1] + 1;
        }
    }
    // Distinct directions only (scaled to a largest coefficient of 1), the
    // sparsest first; ties keep the order found, so the result is
    // deterministic.
    let mut dirs: Vec<Vec<f64>> = Vec::new();
    for x in cands {
        let top = largest(&x);
        if top == 0.0 {
            continue;
        }
        let x: Vec<f64> = x.iter().map(|v| v / top).collect();
        let same = |y: &Vec<f64>| y.iter().zip(&x).all(|(a, b)| (a - b).abs() <= 1e-12);
        if !dirs.iter().any(same) {
            dirs.push(x);
        }
    }
    dirs.sort_by_key(|x| nnz(x));
    dirs.truncate(SPARSE_CANDIDATES);
    let dense: usize = us.iter().map(|u| nnz(&cleaned(u.clone()))).sum();
    let m = DMatrix::from_row_slice(mask.rows, mask.cols, &mask.coeffs);
    // Every k of the sparsest candidates: the fewest nonzeros within the
    // mass bound, then the least mass.
    let mut best: Option<(usize, f64, Terms)> = None;
    let mut pick: Vec<usize> = (0..k).collect();
    while k <= dirs.len() {
        let z: usize = pick.iter().map(|&i| nnz(&dirs[i])).sum();
        if z < dense && best.as_ref().is_none_or(|b| z <= b.0) {
            let u = DMatrix::from_fn(n, k, |i, j| dirs[pick[j]][i]);
            let sv = u.singular_values();
            if sv.min() > 1e-8 * sv.max() {
                if let Ok(w) = u.clone().svd(true, true).solve(&m, 0.0) {
                    let t = balanced(mask, &u, &w);
                    let mass = abs_mass(&t);
                    let better = best.as_ref().is_none_or(|b| z < b.0 || mass < b.1);
                    if mass <= max_mass && better {
                        best = Some((z, mass, t));
                    }
                }
            }
        }
        let Some(i) = (0..k).rev().find(|&i| pick[i] < dirs.len() - k + i) else {
            break;
        };
        pick[i] += 1;
        for j in i + 1..k {
            pick[j] = pick[j - 1] + 1;
        }
    }
    best.map(|b| b.2)
}

/// The terms `u_j ⊗ w_j` (columns of `u`, rows of `w`), each with its two
/// factors' sizes balanced and the axis-0 one's largest coefficient positive
/// (as the SVD's terms).
fn balanced(mask: &Mask2, u: &nalgebra::DMatrix<f64>, w: &nalgebra::DMatrix<f64>) -> Terms {
    (0..u.ncols())
        .map(|j| {
            let uj: Vec<f64> = u.column(j).iter().copied().collect();
            let wj: Vec<f64> = w.row(j).iter().copied().collect();
            let (a, b) = (largest(&uj), largest(&wj).abs());
            let c = if b > 0.0 { (b / a.abs()).sqrt() } else { 1.0 }.copysign(a);
            term(mask, uj.iter().map(|x| x * c), wj.iter().map(|x| x / c))
        })
        .collect()
}

/// `Σ_k u_k ⊗ v_k` as one mask (the terms must share arity and box, as
/// [`low_rank_terms`] gives them).
pub fn compose_terms(terms: &[(Mask1, Mask1)]) -> Mask2 {
    let (u0, v0) = &terms[0];
    let mut m = Mask2::outer(u0, v0);
    for (u, v) in &terms[1..] {
        for (i, row) in m.coeffs.chunks_mut(v0.coeffs.len().max(1)).enumerate() {
            for (a, vj) in row.iter_mut().zip(&v.coeffs) {
                *a += u.coeffs[i] * vj;
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    fn random1(rng: &mut StdRng, arity: usize, lo: i64, n: usize) -> Mask1 {
        Mask1 {
            arity,
            lo,
            coeffs: (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect(),
        }
    }

    fn w6() -> Mask2 {
        match crate::bench::w6_scheme().unwrap() {
            crate::scheme::Scheme::Custom(crate::scheme::CustomMasks::Grid(m)) => m[0].clone(),
            _ => unreachable!("W6 is a custom grid scheme"),
        }
    }

    /// Every entry of `Σ terms` within `tol` of `m`'s.
    fn assert_reconstructs(m: &Mask2, terms: &[(Mask1, Mask1)], tol: f64) {
        let back = compose_terms(terms);
        for (a, b) in m.coeffs.iter().zip(&back.coeffs) {
            assert!((a - b).abs() < tol, "{a} vs {b}");
        }
    }

    #[test]
    fn w6_has_rank_two_and_reconstructs() {
        let m = w6();
        assert_eq!(numerical_rank(&m), Some(2));
        let t = low_rank_terms(&m, MAX_TERMS).expect("W6 is low-rank");
        assert_eq!(t.len(), 2);
        assert!(terms_match(&m, &t));
        assert_reconstructs(&m, &t, 1e-14);
        assert!(low_rank_terms(&m, 1).is_none(), "rank 2 is not rank 1");
    }

    /// W6 is `(p⊗p + s⊗s)/2` with `s` zero at both ends of the box: the
    /// terms' axis-0 factors are `s` (two zeros) and a combination with two
    /// more zeros, not the SVD's dense pair; still exact.
    #[test]
    fn w6_terms_are_sparse_on_axis_0() {
        let m = w6();
        let t = low_rank_terms(&m, MAX_TERMS).unwrap();
        let zeros: Vec<Vec<usize>> = t
            .iter()
            .map(|(u, _)| {
                (0..u.coeffs.len())
                    .filter(|&i| u.coeffs[i] == 0.0)
                    .collect()
            })
            .collect();
        assert_eq!(zeros, [vec![0, 6], vec![2, 4]], "{t:?}");
        let s = [0.0, 1.0, 4.0, 6.0, 4.0, 1.0, 0.0];
        let u0 = &t[0].0.coeffs;
        for (a, b) in u0.iter().zip(s) {
            assert!((a / u0[3] - b / 6.0).abs() < 1e-15, "{u0:?} is not s");
        }
        assert_reconstructs(&m, &t, 1e-15);
    }

    #[test]
    fn random_rank_three_is_recovered() {
        let mut rng = StdRng::seed_from_u64(0x10e_3a4c);
        for (arity, rows, cols) in [(2, 7, 5), (3, 9, 11), (2, 4, 13)] {
            let terms: Terms = (0..3)
                .map(|_| {
                    (
                        random1(&mut rng, arity, -2, rows),
                        random1(&mut rng, arity, 1, cols),
                    )
                })
                .collect();
            let m = compose_terms(&terms);
            assert_eq!(numerical_rank(&m), Some(3), "{rows}×{cols}");
            let t = low_rank_terms(&m, MAX_TERMS).expect("rank 3");
            assert_eq!(t.len(), 3);
            assert_eq!([t[0].0.lo, t[0].1.lo], [-2, 1]);
            assert_reconstructs(&m, &t, 1e-13);
            assert!(low_rank_terms(&m, 2).is_none(), "rank 3 within 2 terms");
        }
    }

    #[test]
    fn full_rank_random_mask_is_high_rank() {
        let mut rng = StdRng::seed_from_u64(0xf011);
        let coeffs: Vec<f64> = (0..81).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let m = Mask2::new(2, [0, 0], 9, 9, coeffs).unwrap();
        assert_eq!(numerical_rank(&m), Some(9));
        assert!(low_rank_terms(&m, MAX_TERMS).is_none());
        assert!(
            low_rank_terms(&m, 9).is_none(),
            "full rank is never low rank"
        );
    }

    #[test]
    fn a_wrong_term_does_not_match() {
        let t = low_rank_terms(&w6(), MAX_TERMS).unwrap();
        let mut bad = t.clone();
        bad[1].1.coeffs[3] += 1e-6;
        assert!(!terms_match(&w6(), &bad));
        assert!(!terms_match(&w6(), &t[..1]));
        assert!(!terms_match(&w6(), &[]));
    }

    #[test]
    fn zero_and_oversized_masks_are_not_low_rank() {
        let z = Mask2::new(2, [0, 0], 3, 3, vec![0.0; 9]).unwrap();
        assert_eq!(numerical_rank(&z), Some(0));
        assert!(low_rank_terms(&z, MAX_TERMS).is_none());
        let n = MAX_SIDE + 1;
        let big = Mask2::new(2, [0, 0], n, 1, vec![1.0; n]).unwrap();
        assert_eq!(numerical_rank(&big), None);
    }
}
