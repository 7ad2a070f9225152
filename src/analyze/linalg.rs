//! Small dense real matrices: products and the spectral radius.
//!
//! The eigenvalues come from nalgebra's real Schur decomposition
//! (Hessenberg reduction and Francis double-shift QR). It is backward
//! stable: the computed eigenvalues are exact for a matrix within a few ulps
//! of the input (a defective eigenvalue of multiplicity m moves by up to
//! about `ε^{1/m}`). Bounds that are claimed do not rest on these floats
//! alone: [`super::rigor`] encloses them with exact arithmetic.

/// A square row-major matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct Mat {
    /// The order n.
    pub n: usize,
    /// `n·n` entries, row-major.
    pub a: Vec<f64>,
}

impl Mat {
    /// The n×n zero matrix.
    pub fn zeros(n: usize) -> Mat {
        Mat {
            n,
            a: vec![0.0; n * n],
        }
    }

    /// Entry (i, j).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.n + j]
    }

    /// `self · o`.
    pub fn mul(&self, o: &Mat) -> Mat {
        let n = self.n;
        let mut c = vec![0.0; n * n];
        for i in 0..n {
            for k in 0..n {
                let x = self.a[i * n + k];
                if x == 0.0 {
                    continue;
                }
                for j in 0..n {
                    c[i * n + j] += x * o.a[k * n + j];
                }
            }
        }
        Mat { n, a: c }
    }

    /// The largest absolute row sum.
    pub fn norm_inf(&self) -> f64 {
        self.a
            .chunks(self.n.max(1))
            .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    /// The spectral radius `max |λ|`; `None` if the QR iteration fails to converge.
    pub fn spectral_radius(&self) -> Option<f64> {
        let ev = eigenvalues(self)?;
        Some(ev.iter().map(|(re, im)| re.hypot(*im)).fold(0.0, f64::max))
    }
}

/// Schur sweeps allowed per eigenvalue before the decomposition is given up.
const SWEEPS_PER_EIGENVALUE: usize = 60;

/// The eigenvalues `(re, im)` of `m`; `None` if the entries are not finite
/// or the Schur iteration does not converge (60 sweeps per eigenvalue).
pub fn eigenvalues(m: &Mat) -> Option<Vec<(f64, f64)>> {
    let n = m.n;
    if n == 0 {
        return Some(vec![]);
    }
    if m.a.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let big = m.a.iter().fold(0.0f64, |b, x| b.max(x.abs()));
    if big == 0.0 {
        // nalgebra's Schur gives up on the zero matrix (it scales by its norm).
        return Some(vec![(0.0, 0.0); n]);
    }
    // Scaling by a power of two is exact and keeps the iteration in range.
    let scale = 2f64.powi(-(big.log2().ceil() as i32));
    let a = nalgebra::DMatrix::from_row_slice(n, n, &m.a) * scale;
    let schur = nalgebra::Schur::try_new(a, f64::EPSILON, SWEEPS_PER_EIGENVALUE * n)?;
    let ev = schur.complex_eigenvalues();
    if ev.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return None;
    }
    Some(ev.iter().map(|z| (z.re / scale, z.im / scale)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(n: usize, a: &[f64]) -> Mat {
        Mat { n, a: a.to_vec() }
    }

    fn sorted_moduli(m: &Mat) -> Vec<f64> {
        let mut v: Vec<f64> = eigenvalues(m)
            .unwrap()
            .iter()
            .map(|(a, b)| a.hypot(*b))
            .collect();
        v.sort_by(f64::total_cmp);
        v
    }

    #[test]
    fn companion_matrix_roots() {
        // x^4 − 10x^3 + 35x^2 − 50x + 24 = (x−1)(x−2)(x−3)(x−4)
        let m = mat(
            4,
            &[
                10.0, -35.0, 50.0, -24.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
                0.0,
            ],
        );
        let v = sorted_moduli(&m);
        for (a, b) in v.iter().zip([1.0, 2.0, 3.0, 4.0]) {
            assert!((a - b).abs() < 1e-10, "{v:?}");
        }
    }

    #[test]
    fn rotation_has_complex_pair() {
        let (c, s) = (0.6f64, 0.8f64);
        let m = mat(
            3,
            &[2.0 * c, -2.0 * s, 0.0, 2.0 * s, 2.0 * c, 0.0, 0.0, 0.0, 0.5],
        );
        let ev = eigenvalues(&m).unwrap();
        assert!((m.spectral_radius().unwrap() - 2.0).abs() < 1e-12, "{ev:?}");
        assert!(ev.iter().any(|(_, im)| (im.abs() - 1.6).abs() < 1e-12));
    }

    #[test]
    fn triangular_and_jordan() {
        let m = mat(3, &[0.25, 1.0, 7.0, 0.0, 0.25, 3.0, 0.0, 0.0, -0.1]);
        assert!((m.spectral_radius().unwrap() - 0.25).abs() < 1e-7);
        let z = Mat::zeros(5);
        assert_eq!(z.spectral_radius(), Some(0.0));
        let one = mat(1, &[-3.0]);
        assert_eq!(one.spectral_radius(), Some(3.0));
    }

    #[test]
    fn random_matrices_match_power_bounds() {
        // ρ ≤ ‖A^k‖^{1/k} for every k, and ‖A^k‖^{1/k} → ρ.
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for n in 1..9 {
            let m = Mat {
                n,
                a: (0..n * n).map(|_| next()).collect(),
            };
            let rho = m.spectral_radius().unwrap();
            let mut p = m.clone();
            for _ in 0..7 {
                p = p.mul(&p);
            }
            let est = p.norm_inf().powf(1.0 / 128.0);
            assert!(rho <= est * (1.0 + 1e-9), "n={n}: ρ={rho} > {est}");
            assert!(rho >= est * 0.9, "n={n}: ρ={rho} ≪ {est}");
        }
    }
}
