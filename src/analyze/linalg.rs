//! Small dense real matrices: products and the spectral radius.
//!
//! The spectral radius comes from the eigenvalues of the balanced matrix,
//! reduced to Hessenberg form by stabilised elimination and iterated by the
//! Francis double-shift QR algorithm (the EISPACK `balanc`/`elmhes`/`hqr`
//! sequence). It is backward stable: the computed eigenvalues are exact for a
//! matrix within a few ulps of the input (a defective eigenvalue of
//! multiplicity m moves by up to about `ε^{1/m}`).

// The EISPACK algorithms are written over index ranges of a 1-based array;
// iterator rewrites would obscure the correspondence with the references.
#![allow(clippy::needless_range_loop)]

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

/// The eigenvalues `(re, im)` of `m`; `None` if QR does not converge in 60
/// iterations per eigenvalue.
pub fn eigenvalues(m: &Mat) -> Option<Vec<(f64, f64)>> {
    let n = m.n;
    if n == 0 {
        return Some(vec![]);
    }
    if m.a.iter().any(|x| !x.is_finite()) {
        return None;
    }
    // 1-based working copy: the classic algorithms index that way.
    let mut a = vec![vec![0.0; n + 1]; n + 1];
    for i in 0..n {
        for j in 0..n {
            a[i + 1][j + 1] = m.get(i, j);
        }
    }
    balance(&mut a, n);
    elmhes(&mut a, n);
    for i in 1..=n {
        for j in 1..i.saturating_sub(1) {
            a[i][j] = 0.0;
        }
    }
    hqr(&mut a, n)
}

fn balance(a: &mut [Vec<f64>], n: usize) {
    const RADIX: f64 = 2.0;
    let sqrdx = RADIX * RADIX;
    let mut done = false;
    let mut rounds = 0;
    while !done && rounds < 100 {
        done = true;
        rounds += 1;
        for i in 1..=n {
            let (mut r, mut c) = (0.0, 0.0);
            for j in 1..=n {
                if j != i {
                    c += a[j][i].abs();
                    r += a[i][j].abs();
                }
            }
            if c != 0.0 && r != 0.0 {
                let mut g = r / RADIX;
                let mut f = 1.0;
                let s = c + r;
                while c < g {
                    f *= RADIX;
                    c *= sqrdx;
                }
                g = r * RADIX;
                while c > g {
                    f /= RADIX;
                    c /= sqrdx;
                }
                if (c + r) / f < 0.95 * s {
                    done = false;
                    let g = 1.0 / f;
                    for j in 1..=n {
                        a[i][j] *= g;
                    }
                    for row in a.iter_mut().take(n + 1).skip(1) {
                        row[i] *= f;
                    }
                }
            }
        }
    }
}

fn elmhes(a: &mut [Vec<f64>], n: usize) {
    for m in 2..n {
        let mut x = 0.0f64;
        let mut i = m;
        for j in m..=n {
            if a[j][m - 1].abs() > x.abs() {
                x = a[j][m - 1];
                i = j;
            }
        }
        if i != m {
            for j in (m - 1)..=n {
                let t = a[i][j];
                a[i][j] = a[m][j];
                a[m][j] = t;
            }
            for row in a.iter_mut().take(n + 1).skip(1) {
                row.swap(i, m);
            }
        }
        if x != 0.0 {
            for i in (m + 1)..=n {
                let mut y = a[i][m - 1];
                if y != 0.0 {
                    y /= x;
                    a[i][m - 1] = y;
                    for j in m..=n {
                        a[i][j] -= y * a[m][j];
                    }
                    for row in a.iter_mut().take(n + 1).skip(1) {
                        row[m] += y * row[i];
                    }
                }
            }
        }
    }
}

fn sign(a: f64, b: f64) -> f64 {
    if b >= 0.0 {
        a.abs()
    } else {
        -a.abs()
    }
}

#[allow(clippy::many_single_char_names)]
fn hqr(a: &mut [Vec<f64>], n: usize) -> Option<Vec<(f64, f64)>> {
    let mut wr = vec![0.0; n + 1];
    let mut wi = vec![0.0; n + 1];
    let mut anorm = 0.0;
    for i in 1..=n {
        for j in i.saturating_sub(1).max(1)..=n {
            anorm += a[i][j].abs();
        }
    }
    let mut nn = n;
    let mut t = 0.0;
    let (mut x, mut y, mut z, mut w);
    while nn >= 1 {
        let mut its = 0;
        loop {
            let mut l = nn;
            while l >= 2 {
                let mut s = a[l - 1][l - 1].abs() + a[l][l].abs();
                if s == 0.0 {
                    s = anorm;
                }
                if a[l][l - 1].abs() + s == s {
                    a[l][l - 1] = 0.0;
                    break;
                }
                l -= 1;
            }
            x = a[nn][nn];
            if l == nn {
                wr[nn] = x + t;
                wi[nn] = 0.0;
                nn -= 1;
            } else {
                y = a[nn - 1][nn - 1];
                w = a[nn][nn - 1] * a[nn - 1][nn];
                if l == nn - 1 {
                    let p = 0.5 * (y - x);
                    let q = p * p + w;
                    z = q.abs().sqrt();
                    x += t;
                    if q >= 0.0 {
                        z = p + sign(z, p);
                        wr[nn - 1] = x + z;
                        wr[nn] = x + z;
                        if z != 0.0 {
                            wr[nn] = x - w / z;
                        }
                        wi[nn - 1] = 0.0;
                        wi[nn] = 0.0;
                    } else {
                        wr[nn - 1] = x + p;
                        wr[nn] = x + p;
                        wi[nn - 1] = -z;
                        wi[nn] = z;
                    }
                    nn -= 2;
                } else {
                    if its == 60 {
                        return None;
                    }
                    if its == 10 || its == 20 || its == 40 {
                        t += x;
                        for i in 1..=nn {
                            a[i][i] -= x;
                        }
                        let s = a[nn][nn - 1].abs() + a[nn - 1][nn - 2].abs();
                        x = 0.75 * s;
                        y = x;
                        w = -0.4375 * s * s;
                    }
                    its += 1;
                    let (mut p, mut q, mut r): (f64, f64, f64);
                    let mut m = nn - 2;
                    loop {
                        z = a[m][m];
                        r = x - z;
                        let s = y - z;
                        p = (r * s - w) / a[m + 1][m] + a[m][m + 1];
                        q = a[m + 1][m + 1] - z - r - s;
                        r = a[m + 2][m + 1];
                        let s = p.abs() + q.abs() + r.abs();
                        p /= s;
                        q /= s;
                        r /= s;
                        if m == l {
                            break;
                        }
                        let u = a[m][m - 1].abs() * (q.abs() + r.abs());
                        let v = p.abs() * (a[m - 1][m - 1].abs() + z.abs() + a[m + 1][m + 1].abs());
                        if u + v == v {
                            break;
                        }
                        m -= 1;
                    }
                    for i in (m + 2)..=nn {
                        a[i][i - 2] = 0.0;
                        if i != m + 2 {
                            a[i][i - 3] = 0.0;
                        }
                    }
                    let mut k = m;
                    while k < nn {
                        if k != m {
                            p = a[k][k - 1];
                            q = a[k + 1][k - 1];
                            r = 0.0;
                            if k != nn - 1 {
                                r = a[k + 2][k - 1];
                            }
                            x = p.abs() + q.abs() + r.abs();
                            if x != 0.0 {
                                p /= x;
                                q /= x;
                                r /= x;
                            }
                        }
                        let s = sign((p * p + q * q + r * r).sqrt(), p);
                        if s != 0.0 {
                            if k == m {
                                if l != m {
                                    a[k][k - 1] = -a[k][k - 1];
                                }
                            } else {
                                a[k][k - 1] = -s * x;
                            }
                            p += s;
                            x = p / s;
                            y = q / s;
                            z = r / s;
                            q /= p;
                            r /= p;
                            for j in k..=nn {
                                p = a[k][j] + q * a[k + 1][j];
                                if k != nn - 1 {
                                    p += r * a[k + 2][j];
                                    a[k + 2][j] -= p * z;
                                }
                                a[k + 1][j] -= p * y;
                                a[k][j] -= p * x;
                            }
                            let mmin = if nn < k + 3 { nn } else { k + 3 };
                            for row in a.iter_mut().take(mmin + 1).skip(l) {
                                p = x * row[k] + y * row[k + 1];
                                if k != nn - 1 {
                                    p += z * row[k + 2];
                                    row[k + 2] -= p * r;
                                }
                                row[k + 1] -= p * q;
                                row[k] -= p;
                            }
                        }
                        k += 1;
                    }
                }
            }
            if nn < 2 || l >= nn.saturating_sub(1) {
                break;
            }
        }
    }
    Some((1..=n).map(|i| (wr[i], wi[i])).collect())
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
