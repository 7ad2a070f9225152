//! Rigorous rounding: directed conversions of exact rationals to f64,
//! outward-rounded `−log_r(v)/L`, and certified lower bounds on the spectral
//! radius of an exact rational matrix.
//!
//! Every Hölder bound that `subdiv analyze` reports passes through here, so
//! that a lower bound is never above the truth and an upper bound never below
//! it, whatever the rounding of the f64 computations that found them. Where
//! the truth is a rational `j/L` (an exact norm or eigenvalue equal to
//! `r^{−j}`), the bound is that rational, not a double near it.
//!
//! ## Spectral radius
//! For a real matrix `A` with characteristic polynomial `p` of degree n and
//! any complex `z`, some eigenvalue λ satisfies `|z − λ| ≤ n·|p(z)/p'(z)|`
//! (since `p'/p(z) = Σ 1/(z − λ_i)`). With `z` the f64 eigenvalue of largest
//! modulus and `p` computed exactly (Faddeev–LeVerrier over the rationals),
//! `ρ(A) ≥ |z| − n|p(z)/p'(z)|` is a certified lower bound; it is exact
//! (`ρ(A) ≥ |z|`) when `p(z) = 0` exactly. The matrix is taken as an integer
//! matrix over one denominator, so the whole computation runs in integer
//! arithmetic (no rational normalisation).

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, ToPrimitive, Zero};

/// An exact rational (arbitrary precision).
pub type Q = BigRational;

/// Relative margin applied to each f64 result of `ln` and division chains:
/// 16 ulps, far above the error of glibc's `ln` (< 1 ulp) and three roundings.
const REL: f64 = 16.0 * f64::EPSILON;

/// The exact rational value of a finite double.
pub fn q_of(x: f64) -> Q {
    BigRational::from_float(x).expect("finite double")
}

/// The next double above `x` (`f64::next_up`, which needs Rust 1.86).
pub fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

/// The next double below `x`.
pub fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// The largest double ≤ `q`.
pub fn to_f64_down(q: &Q) -> f64 {
    let x = q
        .to_f64()
        .unwrap_or(if q.is_negative() { f64::MIN } else { f64::MAX });
    if !x.is_finite() {
        return if x > 0.0 { f64::MAX } else { f64::NEG_INFINITY };
    }
    if q_of(x) > *q {
        next_down(x)
    } else {
        x
    }
}

/// The smallest double ≥ `q`.
pub fn to_f64_up(q: &Q) -> f64 {
    -to_f64_down(&-q.clone())
}

/// Rounding direction of a bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dir {
    /// The result must not exceed the true value.
    Down,
    /// The result must not be below the true value.
    Up,
}

/// `−ln(v)/(L ln r)` rounded in direction `dir`, for `v` a double already
/// rounded so that this direction is safe (`v` rounded up for `Down`, down
/// for `Up`). `v = 0` gives `+∞`.
pub fn neg_log_r(v: f64, r: usize, l: usize, dir: Dir) -> f64 {
    if v <= 0.0 {
        return f64::INFINITY;
    }
    let s = -v.ln() / (l as f64 * (r as f64).ln());
    let m = s.abs() * REL + f64::MIN_POSITIVE;
    match dir {
        Dir::Down => s - m,
        Dir::Up => s + m,
    }
}

/// When `v = r^{−j}` exactly, the rational `j/L` (the exponent `−log_r(v)/L`).
pub fn exact_neg_log_r(v: &Q, r: usize, l: usize) -> Option<Q> {
    if !v.is_positive() {
        return None;
    }
    let (n, d) = (v.numer().clone(), v.denom().clone());
    let rb = BigInt::from(r);
    // v = r^{−j}: for j ≥ 0, n = 1 and d = r^j; for j < 0, d = 1 and n = r^{−j}.
    let power = |mut x: BigInt| -> Option<i64> {
        let mut k = 0i64;
        while x > BigInt::one() {
            if !(&x % &rb).is_zero() {
                return None;
            }
            x /= &rb;
            k += 1;
        }
        (x == BigInt::one()).then_some(k)
    };
    let j = if n.is_one() {
        power(d)?
    } else if d.is_one() {
        -power(n)?
    } else {
        return None;
    };
    Some(Q::new(BigInt::from(j), BigInt::from(l)))
}

/// The characteristic polynomial `det(xI − B)` of an integer matrix,
/// coefficients from the constant term up (monic, degree n), by
/// Faddeev–LeVerrier in integer arithmetic (the divisions by k are exact
/// because the coefficients are integers).
pub fn char_poly_int(b: &[Vec<BigInt>]) -> Vec<BigInt> {
    let n = b.len();
    let mut c = vec![BigInt::zero(); n + 1];
    c[n] = BigInt::one();
    // M_0 = 0; M_k = B M_{k−1} + c_{n−k+1} I; c_{n−k} = −tr(B M_k)/k.
    let mut m = vec![vec![BigInt::zero(); n]; n];
    for k in 1..=n {
        for (i, row) in m.iter_mut().enumerate() {
            row[i] += &c[n - k + 1];
        }
        let bm = mat_mul_int(b, &m);
        let tr: BigInt = (0..n).map(|i| bm[i][i].clone()).sum();
        c[n - k] = -tr / BigInt::from(k);
        m = bm;
    }
    c
}

/// The exact product of two square integer matrices.
pub fn mat_mul_int(a: &[Vec<BigInt>], b: &[Vec<BigInt>]) -> Vec<Vec<BigInt>> {
    let n = a.len();
    let mut c = vec![vec![BigInt::zero(); n]; n];
    for i in 0..n {
        for k in 0..n {
            if a[i][k].is_zero() {
                continue;
            }
            for j in 0..n {
                if !b[k][j].is_zero() {
                    c[i][j] += &a[i][k] * &b[k][j];
                }
            }
        }
    }
    c
}

/// Rational numbers over one common denominator: `(integers, den)`.
pub fn common_denominator(v: &[Q]) -> (Vec<BigInt>, BigInt) {
    let den = v.iter().fold(BigInt::one(), |d, x| {
        num_integer::Integer::lcm(&d, x.denom())
    });
    let ints = v.iter().map(|x| x.numer() * (&den / x.denom())).collect();
    (ints, den)
}

/// The integer parts of a double: `x = mant · 2^exp` exactly.
fn split(x: f64) -> (BigInt, i64) {
    let q = q_of(x);
    let d = q.denom().clone();
    let exp = -(d.bits() as i64 - 1);
    (q.numer().clone(), exp)
}

/// `P = E^n p(W/E)` and `P' = E^{n−1} p'(W/E)` for a Gaussian integer
/// `W = (wr, wi)` and `E > 0`, by homogeneous Horner (integers only).
fn eval_homogeneous(
    p: &[BigInt],
    wr: &BigInt,
    wi: &BigInt,
    e: &BigInt,
) -> ((BigInt, BigInt), (BigInt, BigInt)) {
    let n = p.len() - 1;
    let mul = |a: &(BigInt, BigInt)| (&a.0 * wr - &a.1 * wi, &a.0 * wi + &a.1 * wr);
    // Powers of E.
    let mut ep = vec![BigInt::one()];
    for _ in 0..n {
        let last = ep.last().expect("nonempty") * e;
        ep.push(last);
    }
    let mut v = (p[n].clone(), BigInt::zero());
    let mut d = (BigInt::zero(), BigInt::zero());
    for k in (0..n).rev() {
        // D_k = D_{k+1}·W + V_{k+1} ends at P' = Σ j c_j W^{j−1} E^{n−j}.
        let dm = mul(&d);
        d = (dm.0 + &v.0, dm.1 + &v.1);
        let vm = mul(&v);
        v = (vm.0 + &p[k] * &ep[n - k], vm.1);
    }
    (v, d)
}

/// A certified lower bound on a spectral radius.
#[derive(Debug, Clone, PartialEq)]
pub struct RhoLower {
    /// A double ≤ ρ(A).
    pub value: f64,
    /// `Some(|λ|)` when an eigenvalue λ is known exactly and is rational
    /// (then `ρ(A) ≥ |λ|` exactly).
    pub exact: Option<Q>,
}

/// One evaluation: the bound, `P`, `P'` and `W = (wr, wi)`, `E`.
type Probe = (
    RhoLower,
    (BigInt, BigInt),
    (BigInt, BigInt),
    BigInt,
    BigInt,
    BigInt,
);

/// A certified lower bound on `ρ(A)` for `A = B/den` (`B` an integer
/// matrix, `den > 0`) from the approximate eigenvalue `z = (re, im)` of `A`
/// (see the module docs); `None` when the bound is useless (`p'(z) = 0`, or
/// the inclusion disc reaches 0).
pub fn certify_rho(b: &[Vec<BigInt>], den: &BigInt, z: (f64, f64)) -> Option<RhoLower> {
    let n = b.len();
    let p = char_poly_int(b);
    let den_q = Q::from_integer(den.clone());
    // The eigenvalue of B is w = den·z; write w = W/E with integers.
    let try_at = |zr: f64, zi: f64| -> Option<Probe> {
        let (mr, er) = split(zr);
        let (mi, ei) = split(zi);
        let emin = er.min(ei).min(0);
        let e = BigInt::one() << ((-emin) as u64);
        let wr = &mr * den * (BigInt::one() << ((er - emin) as u64));
        let wi = &mi * den * (BigInt::one() << ((ei - emin) as u64));
        let (pv, dv) = eval_homogeneous(&p, &wr, &wi, &e);
        let abs2_z =
            (Q::from_integer(&wr * &wr + &wi * &wi)) / Q::from_integer(&e * &e) / (&den_q * &den_q);
        if pv.0.is_zero() && pv.1.is_zero() {
            let exact = zi.eq(&0.0).then(|| q_of(zr).abs());
            let value = if zi == 0.0 {
                zr.abs()
            } else {
                next_down(to_f64_down(&abs2_z).sqrt()).max(0.0)
            };
            return Some((RhoLower { value, exact }, pv, dv, wr, wi, e));
        }
        let dp2 = &dv.0 * &dv.0 + &dv.1 * &dv.1;
        if dp2.is_zero() {
            return None;
        }
        let p2 = &pv.0 * &pv.0 + &pv.1 * &pv.1;
        // Radius for A: n·|p(w)/p'(w)|/den = n·|P|/(E·|P'|·den).
        let rad2 = Q::new(BigInt::from(n * n) * p2, dp2 * &e * &e) / (&den_q * &den_q);
        let zlo = next_down(to_f64_down(&abs2_z).sqrt());
        let rad = next_up(to_f64_up(&rad2).sqrt());
        let v = next_down(zlo - rad);
        (v > 0.0).then_some((
            RhoLower {
                value: v,
                exact: None,
            },
            pv,
            dv,
            wr,
            wi,
            e,
        ))
    };
    let first = try_at(z.0, z.1);
    if let Some((r, ..)) = &first {
        if r.exact.is_some() {
            return Some(r.clone());
        }
    }
    // One Newton step, evaluated exactly and rounded to doubles, usually
    // lands on the nearest double of a simple root (and on the root itself
    // when it is a short rational).
    let second = first.as_ref().and_then(|(_, pv, dv, _, _, e)| {
        // p(w)/p'(w) = P/(E·P'); the step for z is that divided by den.
        let dp2 = &dv.0 * &dv.0 + &dv.1 * &dv.1;
        let scale = Q::from_integer(dp2 * e * den);
        let qr = Q::from_integer(&pv.0 * &dv.0 + &pv.1 * &dv.1) / &scale;
        let qi = Q::from_integer(&pv.1 * &dv.0 - &pv.0 * &dv.1) / &scale;
        let nx = z.0 - qr.to_f64().unwrap_or(0.0);
        let ny = if z.1 == 0.0 {
            0.0 // a real root stays on the real axis
        } else {
            z.1 - qi.to_f64().unwrap_or(0.0)
        };
        try_at(nx, ny).map(|t| t.0)
    });
    let first = first.map(|t| t.0);
    match (first, second) {
        (Some(a), Some(b)) => Some(if b.exact.is_some() || b.value > a.value {
            b
        } else {
            a
        }),
        (a, b) => a.or(b),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(n: i64, d: i64) -> Q {
        Q::new(n.into(), d.into())
    }

    #[test]
    fn directed_conversions_bracket_the_rational() {
        for (n, d) in [(1, 10), (-1, 3), (2, 7), (1, 1), (-13, 180)] {
            let v = q(n, d);
            assert!(q_of(to_f64_down(&v)) <= v && q_of(to_f64_up(&v)) >= v);
            assert!(to_f64_up(&v) - to_f64_down(&v) <= f64::EPSILON * 2.0);
        }
    }

    #[test]
    fn exact_exponents_of_powers_of_r() {
        assert_eq!(exact_neg_log_r(&q(1, 16), 2, 1), Some(q(4, 1)));
        assert_eq!(exact_neg_log_r(&q(1, 8), 2, 2), Some(q(3, 2)));
        assert_eq!(exact_neg_log_r(&q(9, 1), 3, 1), Some(q(-2, 1)));
        assert_eq!(exact_neg_log_r(&q(3, 16), 2, 1), None);
    }

    fn ints(v: &[&[i64]]) -> Vec<Vec<BigInt>> {
        v.iter()
            .map(|r| r.iter().map(|&x| BigInt::from(x)).collect())
            .collect()
    }

    #[test]
    fn char_poly_and_certified_radius() {
        // [[2, 1], [1, 2]]: p = x² − 4x + 3, eigenvalues 1 and 3.
        let a = ints(&[&[2, 1], &[1, 2]]);
        let c: Vec<BigInt> = [3, -4, 1].iter().map(|&x| BigInt::from(x)).collect();
        assert_eq!(char_poly_int(&a), c);
        let one = BigInt::one();
        let r = certify_rho(&a, &one, (3.0, 0.0)).unwrap();
        assert_eq!(r.exact, Some(q(3, 1)));
        let r = certify_rho(&a, &one, (3.0 + 1e-9, 0.0)).unwrap();
        assert!(r.value <= 3.0 && r.value > 3.0 - 1e-12, "{}", r.value);
        // The same matrix over 4: eigenvalue 3/4 exactly.
        let r = certify_rho(&a, &BigInt::from(4), (0.75, 0.0)).unwrap();
        assert_eq!(r.exact, Some(q(3, 4)));
        // A rotation-scaling (over 2) with eigenvalues 1/2 ± i/2: ρ = 1/√2.
        let b = ints(&[&[1, -1], &[1, 1]]);
        let r = certify_rho(&b, &BigInt::from(2), (0.5, 0.5 + 1e-10)).unwrap();
        let rho = 0.5f64.sqrt();
        assert!(r.value <= rho && r.value > rho - 1e-9, "{}", r.value);
    }
}
