//! Circumferential differences and their Fourier symbols.
//!
//! Around the circumference the grid is periodic with step `h = 2 pi / n_xi`. Every
//! quantity of the discrete shell that needs neighbours around the circumference
//! takes them through one of six compact stencils (`f_j` the value at station `j`,
//! `S = 2 sin(h/2)`, the chord of a unit circle over one step):
//!
//! ```text
//!   Identity   f_j
//!   Next       f_{j+1}
//!   Forward    (f_{j+1} - f_j) / S                    at the half station j + 1/2
//!   Mean       (f_{j+1} + f_j) / 2                    at the half station j + 1/2
//!   Central    (f_{j+1} - f_{j-1}) / (2 S)            at the station
//!   Second     (f_{j+1} - 2 f_j + f_{j-1}) / S^2      at the station
//! ```
//!
//! Dividing by the chord `S` instead of by `h` makes the differences of the
//! reference positions exact: the chord between two stations of a circle of radius
//! `r`, divided by `S`, has length `r`, so the discrete hoop metric of the undeformed
//! shell is exactly `r^2` and a rigid motion strains nothing (see `shell::strain`).
//!
//! # Symbols in closed form
//! A stencil applied to a harmonic `e^{i m xi}` multiplies it by its symbol. With
//! `t = m h / 2`:
//!
//! ```text
//!   Identity   1
//!   Next       e^{2 i t}
//!   Forward    e^{i t} i sin t / sin(h/2)
//!   Mean       e^{i t} cos t
//!   Central    i sin t cos t / sin(h/2)
//!   Second     -(sin t / sin(h/2))^2
//! ```
//!
//! Summing the stencil's coefficients against the phases instead would cancel:
//! the Second stencil's coefficients are of size `1/h^2` and its symbol at low
//! harmonics of size `m^2`, so a sum loses `log10((n_xi / 2 pi m)^2)` digits, and
//! a product of two such symbols (the bending energy) twice as many: a relative error
//! of `eps (n_xi / 2 pi m)^4`, 1e-3 at `n_xi = 23040`. The closed forms are accurate
//! to a few ulps on every grid; the angles `pi m / n_xi` are reduced exactly in
//! integers before any sine is taken.
//!
//! # Vectors in cylindrical components
//! The discrete shell differences position vectors, whose cylindrical components
//! turn with the station. A harmonic `U e^{i n xi}` of cylindrical components
//! `(U_r, U_xi, U_z)`, differenced by a stencil and expressed in the frame of
//! station `j`, is multiplied by the matrix [`Stencil::cylindrical`]:
//!
//! ```text
//!   [ (s+ + s-)/2     i (s+ - s-)/2   0  ]        s+ = symbol at m = n + 1
//!   [ -i (s+ - s-)/2  (s+ + s-)/2     0  ]        s- = symbol at m = n - 1
//!   [ 0               0               s0 ]        s0 = symbol at m = n
//! ```
//!
//! since the (r, xi) components of a station `k` steps away turn by the angle `k h`,
//! and `e^{i n k h}` times a rotation by `k h` splits into `e^{i (n +- 1) k h}`.

use nalgebra::Matrix3;
use num_complex::Complex64;

/// The circumferential stencils.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stencil {
    Identity,
    /// `f_{j+1}`: the neighbour one step on (symbol `e^{i m h}`).
    Next,
    Forward,
    Mean,
    Central,
    Second,
}

impl Stencil {
    pub const ALL: [Stencil; 6] = [
        Stencil::Identity,
        Stencil::Next,
        Stencil::Forward,
        Stencil::Mean,
        Stencil::Central,
        Stencil::Second,
    ];

    /// Position in [`Stencil::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The cylindrical matrices of every stencil at one harmonic (see
/// [`Circumferential::cylindrical`]), computed once per harmonic.
#[derive(Debug, Clone)]
pub struct Symbols {
    pub harmonic: i64,
    matrices: [Matrix3<Complex64>; 6],
}

impl Symbols {
    pub fn of(&self, s: Stencil) -> &Matrix3<Complex64> {
        &self.matrices[s.index()]
    }
}

/// The stencils of one circumferential grid.
#[derive(Debug, Clone)]
pub struct Circumferential {
    pub n_xi: usize,
    pub dxi: f64,
    /// `sin(h/2)`.
    sin_half: f64,
    cos_table: Vec<f64>,
    sin_table: Vec<f64>,
    /// Every stencil's [`Circumferential::cylindrical`] matrix at harmonic 0, which
    /// is real: an axisymmetric state applies them at every location of every
    /// Newton step, and each costs ten sines to build.
    axisymmetric: [Matrix3<f64>; 6],
}

/// `(sign, j)` with `sin(pi k / n) = sign sin(pi j / n)` and `0 <= j <= n / 2`: the
/// angle reduced exactly, in integers.
fn reduce_pi(k: i64, n: i64) -> (f64, i64) {
    debug_assert!(n > 0);
    let mut k = k.rem_euclid(2 * n);
    let mut sign = 1.0;
    if k >= n {
        k -= n;
        sign = -1.0;
    }
    if 2 * k > n {
        k = n - k;
    }
    (sign, k)
}

/// `sin(pi k / n)` with the angle reduced exactly to `[0, pi/2]` first.
pub fn sin_pi(k: i64, n: i64) -> f64 {
    let (sign, k) = reduce_pi(k, n);
    sign * (std::f64::consts::PI * k as f64 / n as f64).sin()
}

/// `cos(pi k / n)`, as `sin(pi (n - 2k) / 2n)`.
pub fn cos_pi(k: i64, n: i64) -> f64 {
    sin_pi(n - 2 * k.rem_euclid(2 * n), 2 * n)
}

impl Circumferential {
    pub fn new(n_xi: usize) -> Self {
        let n = n_xi as i64;
        // e^{i 2 pi m / n_xi}: the angle 2 pi m / n_xi is pi (2m) / n_xi.
        let cos_table = (0..n).map(|m| cos_pi(2 * m, n)).collect();
        let sin_table = (0..n).map(|m| sin_pi(2 * m, n)).collect();
        let mut c = Self {
            n_xi,
            dxi: 2.0 * std::f64::consts::PI / n_xi as f64,
            sin_half: sin_pi(1, n),
            cos_table,
            sin_table,
            axisymmetric: [Matrix3::zeros(); 6],
        };
        c.axisymmetric = Stencil::ALL.map(|s| c.cylindrical(s, 0).map(|x| x.re));
        c
    }

    /// The matrix of stencil `s` at harmonic 0 (real), as
    /// [`Circumferential::cylindrical`] gives it.
    pub fn axisymmetric(&self, s: Stencil) -> &Matrix3<f64> {
        &self.axisymmetric[s.index()]
    }

    /// `e^{i 2 pi m / n_xi}` for any integer `m`.
    pub fn phase(&self, m: i64) -> Complex64 {
        let k = m.rem_euclid(self.n_xi as i64) as usize;
        Complex64::new(self.cos_table[k], self.sin_table[k])
    }

    /// Angle of station `j`.
    pub fn xi(&self, j: usize) -> f64 {
        self.dxi * j as f64
    }

    /// `sin(h/2)`: half the chord of a unit circle over one step.
    pub fn sin_half(&self) -> f64 {
        self.sin_half
    }

    /// The stencil's offsets and coefficients: `(S f)_j = sum c f_{j + offset}`.
    pub fn stencil_coefficients(&self, s: Stencil) -> Vec<(i64, f64)> {
        let c = 1.0 / (2.0 * self.sin_half);
        match s {
            Stencil::Identity => vec![(0, 1.0)],
            Stencil::Next => vec![(1, 1.0)],
            Stencil::Forward => vec![(0, -c), (1, c)],
            Stencil::Mean => vec![(0, 0.5), (1, 0.5)],
            Stencil::Central => vec![(-1, -0.5 * c), (1, 0.5 * c)],
            Stencil::Second => vec![(-1, c * c), (0, -2.0 * c * c), (1, c * c)],
        }
    }

    /// `(sin, cos)` of `pi k / n_xi`, the angle reduced exactly.
    fn sin_cos_pi(&self, k: i64) -> (f64, f64) {
        let n = self.n_xi as i64;
        (sin_pi(k, n), cos_pi(k, n))
    }

    /// Symbol of `s` at harmonic `m` (any integer), in closed form.
    pub fn symbol(&self, s: Stencil, m: i64) -> Complex64 {
        let (st, ct) = self.sin_cos_pi(m);
        let half_phase = Complex64::new(ct, st);
        match s {
            Stencil::Identity => Complex64::new(1.0, 0.0),
            Stencil::Next => {
                let (s2t, c2t) = self.sin_cos_pi(2 * m);
                Complex64::new(c2t, s2t)
            }
            Stencil::Forward => half_phase * Complex64::new(0.0, st / self.sin_half),
            Stencil::Mean => half_phase * ct,
            Stencil::Central => Complex64::new(0.0, st * ct / self.sin_half),
            Stencil::Second => {
                let q = st / self.sin_half;
                Complex64::new(-q * q, 0.0)
            }
        }
    }

    /// Every stencil's cylindrical matrix at harmonic `n`.
    pub fn symbols(&self, n: i64) -> Symbols {
        Symbols {
            harmonic: n,
            matrices: Stencil::ALL.map(|s| self.cylindrical(s, n)),
        }
    }

    /// The matrix that a stencil applies to the cylindrical components
    /// `(U_r, U_xi, U_z)` of harmonic `n`, in the frame of the station (module doc).
    ///
    /// The half sum `d = (s+ + s-) / 2` and the term `o = i (s+ - s-) / 2` are taken
    /// in closed form too: differencing the two symbols would cancel (`s+ - s-` of
    /// the second difference is of size `n` where each symbol is of size `n^2`, and
    /// that of the neighbour `e^{i m h}` of size `h` where each is of size 1). With
    /// `a = pi n / n_xi`, `b = h / 2`, `E = e^{2 i a}`:
    ///
    /// ```text
    ///   stencil    d                                   o
    ///   Identity   1                                   0
    ///   Next       E cos 2b                            -E sin 2b
    ///   Forward    i e^{ia} (sin a / sin b) cos 2b - sin b      -E cos b
    ///   Mean       e^{ia} cos a - E sin^2 b            -E sin(2b) / 2
    ///   Central    i sin(2a) cos(2b) / (2 sin b)       -cos(2a) cos b
    ///   Second     -(sin a / sin b)^2 - cos 2a         -i sin(2a) cos b / sin b
    /// ```
    ///
    /// Each is a sum of terms of one sign (or a single term) on every grid of four
    /// stations or more, so every entry is accurate to a few ulps of itself.
    pub fn cylindrical(&self, s: Stencil, n: i64) -> Matrix3<Complex64> {
        let (sa, ca) = self.sin_cos_pi(n);
        let (s2a, c2a) = self.sin_cos_pi(2 * n);
        let (sb, cb) = self.sin_cos_pi(1);
        let (s2b, c2b) = self.sin_cos_pi(2);
        let e1 = Complex64::new(ca, sa);
        let e2 = Complex64::new(c2a, s2a);
        let i = Complex64::new(0.0, 1.0);
        let re = |x: f64| Complex64::new(x, 0.0);
        let (d, o) = match s {
            Stencil::Identity => (re(1.0), re(0.0)),
            Stencil::Next => (e2 * c2b, -e2 * s2b),
            Stencil::Forward => (i * e1 * (sa / sb * c2b) - sb, -e2 * cb),
            Stencil::Mean => (e1 * ca - e2 * (sb * sb), -e2 * (0.5 * s2b)),
            Stencil::Central => (i * (s2a * c2b / (2.0 * sb)), re(-c2a * cb)),
            Stencil::Second => {
                let q = sa / sb;
                (re(-q * q - c2a), -i * (s2a * cb / sb))
            }
        };
        let s0 = self.symbol(s, n);
        let z = Complex64::default();
        Matrix3::new(d, o, z, -o, d, z, z, z, s0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed forms are the stencil sums (checked where the sums do not cancel:
    /// a coarse grid), for every stencil and harmonics of both signs.
    #[test]
    fn closed_forms_are_the_stencil_sums() {
        let c = Circumferential::new(12);
        for s in [
            Stencil::Identity,
            Stencil::Next,
            Stencil::Forward,
            Stencil::Mean,
            Stencil::Central,
            Stencil::Second,
        ] {
            for m in -13..=13 {
                let sum: Complex64 = c
                    .stencil_coefficients(s)
                    .iter()
                    .map(|&(k, w)| c.phase(m * k) * w)
                    .sum();
                let closed = c.symbol(s, m);
                assert!(
                    (sum - closed).norm() < 1e-13 * (1.0 + closed.norm()),
                    "{s:?} at m = {m}: sum {sum}, closed form {closed}"
                );
            }
        }
    }

    /// The cylindrical matrix is its definition from the symbols at `n + 1`, `n - 1`
    /// and `n` (module doc), checked on coarse grids where differencing them does
    /// not cancel, for every stencil and harmonics of both signs.
    #[test]
    fn cylindrical_matrices_are_their_definition() {
        for n_xi in [4usize, 7, 12] {
            let c = Circumferential::new(n_xi);
            let i = Complex64::new(0.0, 1.0);
            for s in Stencil::ALL {
                for n in -13..=13 {
                    let (sp, sm) = (c.symbol(s, n + 1), c.symbol(s, n - 1));
                    let (d, o) = ((sp + sm) * 0.5, i * (sp - sm) * 0.5);
                    let m = c.cylindrical(s, n);
                    let scale = 1.0 + sp.norm() + sm.norm();
                    for (got, want) in [
                        (m[(0, 0)], d),
                        (m[(0, 1)], o),
                        (m[(1, 0)], -o),
                        (m[(2, 2)], c.symbol(s, n)),
                    ] {
                        assert!(
                            (got - want).norm() < 1e-14 * scale,
                            "{s:?}, n_xi {n_xi}, n = {n}: {got} against {want}"
                        );
                    }
                }
            }
        }
    }

    /// The symbols and the cylindrical matrices against extended-precision values
    /// (double-double arithmetic with its own trigonometry, `dd` below), up to
    /// `n_xi = 100000`. The reference sums each stencil's coefficients against its
    /// phases and station rotations, the definition, which cancels by up to
    /// `log10((n_xi / 2 pi)^2)` digits; of the 32 digits of double-double at least 21
    /// remain. Every entry of the closed forms must be within 8 ulps of its own size
    /// (2.1 measured; differencing the symbols at `n +- 1` instead misses by 185 ulps
    /// on 180 stations), and an entry that is exactly zero within 4 ulps of the
    /// largest.
    #[test]
    fn symbols_match_extended_precision_up_to_100000_stations() {
        use dd::{Cdd, Dd};
        for n_xi in [3usize, 4, 12, 180, 1440, 23040, 46080, 99_999, 100_000] {
            let c = Circumferential::new(n_xi);
            let nn = n_xi as i64;
            let harmonics = [
                0,
                1,
                2,
                3,
                7,
                100,
                nn / 7,
                nn / 4 - 1,
                nn / 4 + 1,
                nn / 2 - 1,
                nn / 2,
                nn / 2 + 1,
                nn - 1,
                -1,
                -5,
                nn + 3,
            ];
            let half = Dd::from(1.0) / (Dd::from(2.0) * dd::sin_pi(1, nn));
            for s in Stencil::ALL {
                let coefficients: Vec<(i64, Dd)> = match s {
                    Stencil::Identity => vec![(0, Dd::from(1.0))],
                    Stencil::Next => vec![(1, Dd::from(1.0))],
                    Stencil::Forward => vec![(0, -half), (1, half)],
                    Stencil::Mean => vec![(0, Dd::from(0.5)), (1, Dd::from(0.5))],
                    Stencil::Central => vec![(-1, -half * 0.5), (1, half * 0.5)],
                    Stencil::Second => {
                        let h2 = half * half;
                        vec![(-1, h2), (0, -(h2 * 2.0)), (1, h2)]
                    }
                };
                for &n in &harmonics {
                    // sum_k c_k e^{i n k h} [rotation by k h] and the scalar sum.
                    let (mut m00, mut m01, mut m22) = (Cdd::zero(), Cdd::zero(), Cdd::zero());
                    for &(k, ck) in &coefficients {
                        let e = Cdd::new(dd::cos_pi(2 * n * k, nn), dd::sin_pi(2 * n * k, nn)) * ck;
                        m00 = m00 + e * dd::cos_pi(2 * k, nn);
                        m01 = m01 - e * dd::sin_pi(2 * k, nn);
                        m22 = m22 + e;
                    }
                    let got = c.cylindrical(s, n);
                    let entries = [
                        (got[(0, 0)], m00),
                        (got[(1, 1)], m00),
                        (got[(0, 1)], m01),
                        (got[(1, 0)], -m01),
                        (got[(2, 2)], m22),
                        (c.symbol(s, n), m22),
                    ];
                    let largest = entries.iter().map(|(_, r)| r.norm()).fold(0.0, f64::max);
                    for (k, (value, reference)) in entries.iter().enumerate() {
                        let err = (*reference - *value).norm();
                        let size = reference.norm();
                        let (rel, bound) = if size > 1e-24 * largest {
                            (err / size, 8.0 * f64::EPSILON)
                        } else {
                            (err / largest, 4.0 * f64::EPSILON)
                        };
                        assert!(
                            rel <= bound,
                            "{s:?}, n_xi {n_xi}, harmonic {n}, entry {k}: {value} against {reference:?}, {:.1} ulps",
                            rel / f64::EPSILON
                        );
                    }
                }
            }
        }
    }

    /// The exact reduction keeps sin(pi k / n) accurate next to multiples of pi,
    /// where a rounded angle would lose every digit.
    #[test]
    fn reduced_sines_are_accurate_near_pi() {
        let n = 100_000;
        // sin(pi (n - 1) / n) = sin(pi / n).
        let near_pi = sin_pi(n - 1, n);
        let small = (std::f64::consts::PI / n as f64).sin();
        assert!((near_pi / small - 1.0).abs() < 4.0 * f64::EPSILON);
        assert_eq!(sin_pi(n, n), 0.0);
        assert_eq!(cos_pi(n / 2, n), 0.0);
        assert!((cos_pi(1, n) - (std::f64::consts::PI / n as f64).cos()).abs() < 2e-16);
    }

    /// The Forward stencil of the reference circle (harmonic 0 of the position
    /// `(r, 0, 0)` in cylindrical components) is its chord divided by `2 sin(h/2)`:
    /// a real vector of length exactly `r`, on every grid.
    #[test]
    fn the_chord_of_the_reference_circle_has_length_r() {
        for n_xi in [3, 8, 180, 100_000] {
            let c = Circumferential::new(n_xi);
            let p = c.cylindrical(Stencil::Forward, 0);
            let chord = p * nalgebra::Vector3::new(
                Complex64::new(2.5, 0.0),
                Complex64::default(),
                Complex64::default(),
            );
            let len = chord.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
            assert!((len - 2.5).abs() < 1e-14, "n_xi {n_xi}: {len}");
            assert!(chord.iter().all(|x| x.im.abs() < 1e-15));
        }
    }

    /// Harmonic 0 has no imaginary part: the real matrices an axisymmetric state
    /// applies drop nothing of the complex ones.
    #[test]
    fn harmonic_zero_is_real_and_cached_as_it_is() {
        for n_xi in [3, 4, 7, 180, 360] {
            let c = Circumferential::new(n_xi);
            for s in Stencil::ALL {
                let m = c.cylindrical(s, 0);
                assert!(m.iter().all(|x| x.im == 0.0), "n_xi {n_xi}, {s:?}: {m}");
                assert_eq!(*c.axisymmetric(s), m.map(|x| x.re), "n_xi {n_xi}, {s:?}");
            }
        }
    }

    /// Double-double arithmetic (a value as an unevaluated sum `hi + lo`, 32
    /// digits) with its own sine and cosine of `pi k / n`: the reference of
    /// `symbols_match_extended_precision_up_to_100000_stations`.
    mod dd {
        use std::ops::{Add, Div, Mul, Neg, Sub};

        #[derive(Debug, Clone, Copy)]
        pub struct Dd {
            pub hi: f64,
            pub lo: f64,
        }

        fn two_sum(a: f64, b: f64) -> (f64, f64) {
            let s = a + b;
            let bb = s - a;
            (s, (a - (s - bb)) + (b - bb))
        }

        fn quick(hi: f64, lo: f64) -> Dd {
            let s = hi + lo;
            Dd {
                hi: s,
                lo: lo - (s - hi),
            }
        }

        impl From<f64> for Dd {
            fn from(x: f64) -> Self {
                Dd { hi: x, lo: 0.0 }
            }
        }
        impl Add for Dd {
            type Output = Dd;
            fn add(self, y: Dd) -> Dd {
                let (s, e) = two_sum(self.hi, y.hi);
                let (t, f) = two_sum(self.lo, y.lo);
                let (s, e) = (s, e + t);
                let r = quick(s, e);
                quick(r.hi, r.lo + f)
            }
        }
        impl Neg for Dd {
            type Output = Dd;
            fn neg(self) -> Dd {
                Dd {
                    hi: -self.hi,
                    lo: -self.lo,
                }
            }
        }
        impl Sub for Dd {
            type Output = Dd;
            fn sub(self, y: Dd) -> Dd {
                self + (-y)
            }
        }
        impl Mul for Dd {
            type Output = Dd;
            fn mul(self, y: Dd) -> Dd {
                let p = self.hi * y.hi;
                let e = self.hi.mul_add(y.hi, -p);
                quick(p, e + (self.hi * y.lo + self.lo * y.hi))
            }
        }
        impl Mul<f64> for Dd {
            type Output = Dd;
            fn mul(self, y: f64) -> Dd {
                self * Dd::from(y)
            }
        }
        impl Div for Dd {
            type Output = Dd;
            fn div(self, y: Dd) -> Dd {
                let q1 = self.hi / y.hi;
                let r = self - y * q1;
                let q2 = r.hi / y.hi;
                let r = r - y * q2;
                let q3 = r.hi / y.hi;
                quick(q1, q2) + Dd::from(q3)
            }
        }

        /// pi to 32 digits.
        const PI: Dd = Dd {
            hi: std::f64::consts::PI,
            lo: 1.224_646_799_147_353_2e-16,
        };

        /// `(sin x, cos x)` by their Taylor series, for `|x| <= pi / 4`.
        fn sin_cos(x: Dd) -> (Dd, Dd) {
            let x2 = x * x;
            let (mut s, mut c) = (x, Dd::from(1.0));
            let (mut ts, mut tc) = (x, Dd::from(1.0));
            for k in 1..24 {
                let k = k as f64;
                ts = -(ts * x2) / Dd::from((2.0 * k) * (2.0 * k + 1.0));
                tc = -(tc * x2) / Dd::from((2.0 * k - 1.0) * (2.0 * k));
                s = s + ts;
                c = c + tc;
            }
            (s, c)
        }

        /// `sin(pi k / n)`: reduced exactly in integers to an angle of at most
        /// pi / 4 of a sine or a cosine.
        pub fn sin_pi(k: i64, n: i64) -> Dd {
            // 0 <= pi k / n <= pi / 2.
            let (sign, k) = super::super::reduce_pi(k, n);
            let v = if 4 * k <= n {
                sin_cos(PI * Dd::from(k as f64) / Dd::from(n as f64)).0
            } else {
                sin_cos(PI * Dd::from((n - 2 * k) as f64) / Dd::from(2.0 * n as f64)).1
            };
            v * sign
        }

        pub fn cos_pi(k: i64, n: i64) -> Dd {
            sin_pi(n - 2 * k.rem_euclid(2 * n), 2 * n)
        }

        /// A complex double-double.
        #[derive(Debug, Clone, Copy)]
        pub struct Cdd {
            pub re: Dd,
            pub im: Dd,
        }

        impl Cdd {
            pub fn new(re: Dd, im: Dd) -> Self {
                Self { re, im }
            }
            pub fn zero() -> Self {
                Self::new(Dd::from(0.0), Dd::from(0.0))
            }
            pub fn norm(&self) -> f64 {
                self.re.hi.hypot(self.im.hi)
            }
        }
        impl Add for Cdd {
            type Output = Cdd;
            fn add(self, y: Cdd) -> Cdd {
                Cdd::new(self.re + y.re, self.im + y.im)
            }
        }
        impl Sub for Cdd {
            type Output = Cdd;
            fn sub(self, y: Cdd) -> Cdd {
                Cdd::new(self.re - y.re, self.im - y.im)
            }
        }
        impl Neg for Cdd {
            type Output = Cdd;
            fn neg(self) -> Cdd {
                Cdd::new(-self.re, -self.im)
            }
        }
        impl Mul<Dd> for Cdd {
            type Output = Cdd;
            fn mul(self, y: Dd) -> Cdd {
                Cdd::new(self.re * y, self.im * y)
            }
        }
        /// Reference minus a double complex, then to double.
        impl Sub<num_complex::Complex64> for Cdd {
            type Output = num_complex::Complex64;
            fn sub(self, y: num_complex::Complex64) -> num_complex::Complex64 {
                let re = self.re - Dd::from(y.re);
                let im = self.im - Dd::from(y.im);
                num_complex::Complex64::new(re.hi + re.lo, im.hi + im.lo)
            }
        }
    }
}
