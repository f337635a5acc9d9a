//! Lévy-type closed forms for a rectangular plate simply supported on
//! `x = 0` and `x = L` and free on `y = 0` and `y = b` (SFSF), the span of
//! MODEL.md "Plate model": natural frequencies and the static deflection
//! under a uniform patch load, for Mindlin (FSDT, the model the RPIM span
//! discretises) and for Kirchhoff plates (the thin limit, Leissa 1969).
//!
//! Mindlin, with the sign conventions of the RPIM span (`gamma = [theta_x +
//! w,x ; theta_y + w,y]`, `M_x = D (theta_x,x + nu theta_y,y)`, ...):
//! `w = W(y) sin(a x)`, `theta_x = X(y) cos(a x)`, `theta_y = Y(y) sin(a x)`,
//! `a = m pi / L` satisfies the hard simple supports (`w = theta_y = M_x =
//! 0`). Mindlin's decomposition `theta = grad(phi) + curl(psi e_z)` turns the
//! equations into `(D lap + I_2 w^2 - S) phi = S w`, a fourth-order equation
//! for `phi` with `lap phi = s phi`,
//!
//! `D s^2 + (I_2 w^2 + I_0 w^2 D / S) s + I_0 w^2 (I_2 w^2 / S - 1) = 0`,
//!
//! and `(D c lap - S + I_2 w^2) psi = 0`, `c = (1 - nu) / 2`, `S = k G h`. With
//! `phi = F(y) sin(a x)`, `psi = H(y) cos(a x)`: `X = a F + H'`, `Y = F' + a H`,
//! `W = (D / S)(F'' - a^2 F) + (I_2 w^2 / S - 1) F`, and each of `F`, `H` is
//! a combination of `cosh`/`sinh` (or `cos`/`sin`) of `y - b/2` with the
//! characteristic roots `mu = a^2 + s`. The free-edge conditions `M_y = M_xy =
//! Q_y = 0` split into a family symmetric in `y` about `b/2` (`W` even) and an
//! antisymmetric one, three conditions at `y = b` each. The hyperbolic
//! functions are scaled by `cosh(kappa b / 2)`, so the 3 x 3 determinants
//! stay well conditioned for thick and thin plates alike.
//!
//! Statics (`omega = 0`, where the two `phi` roots merge into `mu = a^2`):
//! `phi` solves `D lap^2 phi = -p` (the Kirchhoff equation), `w = (D/S) lap
//! phi - phi`; the patch load is expanded in `sin(a x) cos(n pi y / b)`, each
//! term has a closed particular solution, and the homogeneous `cosh`, `y
//! sinh` (and `psi`) parts enforce the free edges.

use std::f64::consts::PI;

/// Shear correction factor `k` (paper Eq. 17).
pub const SHEAR_CORRECTION: f64 = 5.0 / 6.0;

/// A homogeneous isotropic plate, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plate {
    /// `L`, along x (the simply supported edges are `x = 0, L`), m.
    pub length: f64,
    /// `b`, along y (the free edges are `y = 0, b`), m.
    pub width: f64,
    /// `h`, m.
    pub thickness: f64,
    /// Pa.
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    /// kg/m^3.
    pub density: f64,
}

/// Symmetry of a mode's deflection about the centre line `y = b/2`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Symmetry {
    /// `W(y)` even about `b/2` (bending-like modes).
    Symmetric,
    /// `W(y)` odd about `b/2` (torsion-like modes).
    Antisymmetric,
}

/// One natural mode of the SFSF plate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevyMode {
    /// Half-waves along x.
    pub m: usize,
    pub symmetry: Symmetry,
    /// Circular frequency, rad/s.
    pub omega: f64,
}

/// A uniform pressure on `[x0, x1] x [y0, y1]`, N/m^2, positive downward.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchLoad {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
    pub pressure: f64,
}

/// Plate theory of a Lévy solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Theory {
    /// First-order shear deformation (Reissner–Mindlin), with rotary inertia.
    Mindlin,
    /// Classical thin plate, no rotary inertia.
    Kirchhoff,
}

impl Plate {
    /// `D = E h^3 / (12 (1 - nu^2))`, N m.
    pub fn bending_stiffness(&self) -> f64 {
        self.youngs_modulus * self.thickness.powi(3) / (12.0 * (1.0 - self.poisson_ratio.powi(2)))
    }

    /// `S = k G h`, N/m.
    pub fn shear_stiffness(&self) -> f64 {
        SHEAR_CORRECTION * self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio)) * self.thickness
    }

    fn inertia(&self) -> (f64, f64) {
        (
            self.density * self.thickness,
            self.density * self.thickness.powi(3) / 12.0,
        )
    }

    /// Upper end of the Mindlin frequency range the determinant is written
    /// for: `omega^2 < S / I_2` (the thickness-shear cut-off), rad/s.
    pub fn thickness_shear_cutoff(&self) -> f64 {
        (self.shear_stiffness() / self.inertia().1).sqrt()
    }

    /// Sign-carrying, row- and column-normalised frequency determinant of
    /// the free-edge conditions for `m` half-waves: zero at a natural
    /// frequency. Continuous in `omega` below the thickness-shear cut-off.
    pub fn frequency_determinant(
        &self,
        theory: Theory,
        m: usize,
        symmetry: Symmetry,
        omega: f64,
    ) -> f64 {
        let a = m as f64 * PI / self.length;
        let hb = 0.5 * self.width;
        let nu = self.poisson_ratio;
        let d = self.bending_stiffness();
        let s = self.shear_stiffness();
        let (i0, i2) = self.inertia();
        let w2 = omega * omega;
        let (phi_even, psi_even) = match symmetry {
            Symmetry::Symmetric => (true, false),
            Symmetry::Antisymmetric => (false, true),
        };
        match theory {
            Theory::Kirchhoff => {
                // D (W'''' - 2 a^2 W'' + a^4 W) = I_0 w^2 W: mu = a^2 +- beta^2.
                let beta2 = omega * (i0 / d).sqrt();
                let cols: Vec<[f64; 2]> = [a * a + beta2, a * a - beta2]
                    .into_iter()
                    .map(|mu| {
                        let (f, fp) = branch(mu, hb, phi_even);
                        // M_y ~ W'' - nu a^2 W, V_y ~ W''' - (2 - nu) a^2 W'.
                        [(mu - nu * a * a) * f, (mu - (2.0 - nu) * a * a) * fp]
                    })
                    .collect();
                let mut g = [[cols[0][0], cols[1][0]], [cols[0][1], cols[1][1]]];
                normalise(&mut g);
                g[0][0] * g[1][1] - g[0][1] * g[1][0]
            }
            Theory::Mindlin => {
                let (s1, s2) = phi_roots(d, s, i0, i2, w2);
                let mut g = [[0.0; 3]; 3];
                for (col, si) in [s1, s2].into_iter().enumerate() {
                    let mu = a * a + si;
                    let (f, fp) = branch(mu, hb, phi_even);
                    // Rows: M_y / D, M_xy / (D c), Q_y / S (module docs).
                    g[0][col] = (mu - nu * a * a) * f;
                    g[1][col] = 2.0 * a * fp;
                    g[2][col] = (d / s * si + i2 * w2 / s) * fp;
                }
                let mu3 = a * a + (s - i2 * w2) / (d * 0.5 * (1.0 - nu));
                let (h, hp) = branch(mu3, hb, psi_even);
                g[0][2] = a * (1.0 - nu) * hp;
                g[1][2] = (mu3 + a * a) * h;
                g[2][2] = a * h;
                normalise(&mut g);
                det3(&g)
            }
        }
    }

    /// Every natural frequency below `omega_max` with at most `max_m`
    /// half-waves along x, increasing.
    ///
    /// Roots are bracketed by sign changes of [`Plate::frequency_determinant`]
    /// on `scan` equal steps of `(0, omega_max]` and refined by bisection to
    /// machine precision; two roots of one `(m, symmetry)` family closer than
    /// a step would be missed, so choose `scan` generously (1000–4000).
    /// Mindlin: `omega_max` is capped below the thickness-shear cut-off.
    pub fn natural_frequencies(
        &self,
        theory: Theory,
        omega_max: f64,
        max_m: usize,
        scan: usize,
    ) -> Vec<LevyMode> {
        let top = match theory {
            Theory::Mindlin => omega_max.min(0.999 * self.thickness_shear_cutoff()),
            Theory::Kirchhoff => omega_max,
        };
        let mut modes = Vec::new();
        for m in 1..=max_m {
            for symmetry in [Symmetry::Symmetric, Symmetry::Antisymmetric] {
                let f = |w: f64| self.frequency_determinant(theory, m, symmetry, w);
                let step = top / scan as f64;
                let mut lo = 1e-6 * step;
                let mut f_lo = f(lo);
                for i in 1..=scan {
                    let hi = i as f64 * step;
                    let f_hi = f(hi);
                    if f_lo == 0.0 || f_lo.signum() != f_hi.signum() {
                        modes.push(LevyMode {
                            m,
                            symmetry,
                            omega: bisect(&f, lo, hi, f_lo),
                        });
                    }
                    lo = hi;
                    f_lo = f_hi;
                }
            }
        }
        modes.sort_by(|p, q| p.omega.total_cmp(&q.omega));
        modes
    }

    /// Static deflection `w(x, y)` (m, positive up: a downward load gives a
    /// negative value) of the Mindlin plate under `load`, summed over
    /// `m = 1..=terms_x` and `n = 0..=terms_y` of the `sin(m pi x / L)
    /// cos(n pi y / b)` expansion of the load.
    ///
    /// For the paper deck under a 2 m x 2 m patch, 120 x 120 terms agree
    /// with 240 x 240 to about 1e-6 (relative), under and away from the load.
    pub fn static_deflection(
        &self,
        load: &PatchLoad,
        x: f64,
        y: f64,
        terms_x: usize,
        terms_y: usize,
    ) -> f64 {
        let (l, b) = (self.length, self.width);
        let hb = 0.5 * b;
        let yc = y - hb;
        let nu = self.poisson_ratio;
        let d = self.bending_stiffness();
        let s = self.shear_stiffness();
        let c = 0.5 * (1.0 - nu);
        let mut w = 0.0;
        for m in 1..=terms_x {
            let a = m as f64 * PI / l;
            // Sine coefficient of the load's x-profile.
            let am = 2.0 / (l * a) * ((a * load.x0).cos() - (a * load.x1).cos());
            if am == 0.0 {
                continue;
            }
            let lambda3 = (a * a + s / (d * c)).sqrt();
            let mut wm = 0.0;
            for n in 0..=terms_y {
                let beta = n as f64 * PI / b;
                let cn = if n == 0 {
                    (load.y1 - load.y0) / b
                } else {
                    2.0 / (n as f64 * PI) * ((beta * load.y1).sin() - (beta * load.y0).sin())
                };
                if cn == 0.0 {
                    continue;
                }
                // cos(beta y) = cos(n pi / 2) cos(beta yc) - sin(n pi / 2) sin(beta yc).
                let even = n % 2 == 0;
                let parity_sign = if even {
                    if n % 4 == 0 { 1.0 } else { -1.0 }
                } else if n % 4 == 1 {
                    -1.0
                } else {
                    1.0
                };
                // Load in the +w direction.
                let q = -load.pressure * am * cn * parity_sign;
                let k2 = a * a + beta * beta;
                let amp = -q / (d * k2 * k2);
                // Particular F_p = amp g(yc), g = cos or sin of beta yc.
                let g = |t: f64| {
                    if even {
                        (beta * t).cos()
                    } else {
                        (beta * t).sin()
                    }
                };
                let gp = |t: f64| {
                    if even {
                        -beta * (beta * t).sin()
                    } else {
                        beta * (beta * t).cos()
                    }
                };
                let fp_edge = amp * g(hb);
                let fpp_edge = amp * gp(hb);
                let particular = [
                    -(beta * beta + nu * a * a) * fp_edge,
                    2.0 * a * fpp_edge,
                    -(d / s) * k2 * fpp_edge,
                ];
                // Homogeneous basis: F1, F2 (phi), H (psi) of the family.
                let f1 = StaticBasis::new(a, hb, even, false);
                let f2 = StaticBasis::new(a, hb, even, true);
                let h = StaticBasis::new(lambda3, hb, !even, false);
                let mut g3 = nalgebra::Matrix3::<f64>::zeros();
                for (col, f) in [f1, f2].iter().enumerate() {
                    let [v, d1, d2, d3] = f.derivatives(hb);
                    g3[(0, col)] = d2 - nu * a * a * v;
                    g3[(1, col)] = 2.0 * a * d1;
                    g3[(2, col)] = d / s * (d3 - a * a * d1);
                }
                let [hv, h1, h2, _] = h.derivatives(hb);
                g3[(0, 2)] = a * (1.0 - nu) * h1;
                g3[(1, 2)] = h2 + a * a * hv;
                g3[(2, 2)] = a * hv;
                let rhs = -nalgebra::Vector3::from(particular);
                let coef = g3.lu().solve(&rhs).unwrap_or_else(nalgebra::Vector3::zeros);
                // W = (D/S)(F'' - a^2 F) - F for the phi parts.
                let w_of = |f: &StaticBasis| {
                    let [v, _, d2, _] = f.derivatives(yc);
                    d / s * (d2 - a * a * v) - v
                };
                let w_particular = -amp * (1.0 + d * k2 / s) * g(yc);
                wm += w_particular + coef[0] * w_of(&f1) + coef[1] * w_of(&f2);
            }
            w += wm * (a * x).sin();
        }
        w
    }
}

/// Circular frequency of the `m`-th mode of a simply supported Timoshenko
/// beam per unit width of a plate strip (bending `E h^3 / 12`, shear `k G h`,
/// inertia `rho h` and `rho h^3 / 12`): the lower root of
/// `(I_2 w^2 - E I a^2 - k G h)(I_0 w^2 - k G h a^2) = (k G h a)^2`, rad/s.
/// The narrow-plate limit of the symmetric Mindlin family (`M_y = 0` frees
/// the Poisson contraction, so the modulus is `E`, not `E / (1 - nu^2)`).
pub fn timoshenko_beam_omega(plate: &Plate, m: usize) -> f64 {
    let a = m as f64 * PI / plate.length;
    let ei = plate.youngs_modulus * plate.thickness.powi(3) / 12.0;
    let kgh = plate.shear_stiffness();
    let (i0, i2) = plate.inertia();
    let c2 = i2 * i0;
    let c1 = -(i2 * kgh * a * a + i0 * (ei * a * a + kgh));
    let c0 = ei * a.powi(4) * kgh;
    let disc = (c1 * c1 - 4.0 * c2 * c0).sqrt();
    // Lower root, in the cancellation-free form.
    (2.0 * c0 / (-c1 + disc)).sqrt()
}

/// The two roots `s` of the `phi` equation (module docs), positive first.
/// Below the thickness-shear cut-off their product is negative.
fn phi_roots(d: f64, s: f64, i0: f64, i2: f64, w2: f64) -> (f64, f64) {
    let b = i2 * w2 + i0 * w2 * d / s;
    let c = i0 * w2 * (i2 * w2 / s - 1.0);
    let q = -0.5 * (b + (b * b - 4.0 * d * c).sqrt());
    if q == 0.0 {
        return (0.0, 0.0);
    }
    (c / q, q / d)
}

/// `(f, f')` at `y = hb` of the even or odd solution of `f'' = mu f`,
/// centred on the plate's centre line: `cosh`, `sinh / kappa` scaled by
/// `cosh(kappa hb)` for `mu > 0`, `cos`, `sin / kappa` for `mu < 0`, `1`, `y`
/// at `mu = 0`. Continuous in `mu`, so the determinant is.
fn branch(mu: f64, hb: f64, even: bool) -> (f64, f64) {
    if mu > 0.0 {
        let k = mu.sqrt();
        let (c, s) = scaled_cosh_sinh(k, hb, hb);
        if even { (c, k * s) } else { (s / k, c) }
    } else if mu < 0.0 {
        let k = (-mu).sqrt();
        let (c, s) = ((k * hb).cos(), (k * hb).sin());
        if even { (c, -k * s) } else { (s / k, c) }
    } else if even {
        (1.0, 0.0)
    } else {
        (hb, 1.0)
    }
}

/// `(cosh(k y), sinh(k y)) / cosh(k hb)` for `|y| <= hb`, without overflow.
fn scaled_cosh_sinh(k: f64, y: f64, hb: f64) -> (f64, f64) {
    let e1 = (k * (y - hb)).exp();
    let e2 = (-k * (y + hb)).exp();
    let den = 1.0 + (-2.0 * k * hb).exp();
    ((e1 + e2) / den, (e1 - e2) / den)
}

/// Static homogeneous solutions of `(d^2/dy^2 - k^2)^j F = 0` (`j = 1`, or
/// `j = 2` for the `y sinh`/`y cosh` partner), scaled like [`branch`].
#[derive(Debug, Clone, Copy)]
struct StaticBasis {
    k: f64,
    hb: f64,
    even: bool,
    times_y: bool,
}

impl StaticBasis {
    fn new(k: f64, hb: f64, even: bool, times_y: bool) -> Self {
        Self {
            k,
            hb,
            even,
            times_y,
        }
    }

    /// `[F, F', F'', F''']` at `y` (from the centre line).
    fn derivatives(&self, y: f64) -> [f64; 4] {
        let k = self.k;
        let (c, s) = scaled_cosh_sinh(k, y, self.hb);
        // Even: F = C or y S; odd: F = S or y C (C' = k S, S' = k C).
        let (p, q) = if self.even { (c, s) } else { (s, c) };
        if self.times_y {
            [
                y * q,
                q + k * y * p,
                2.0 * k * p + k * k * y * q,
                3.0 * k * k * q + k.powi(3) * y * p,
            ]
        } else {
            [p, k * q, k * k * p, k.powi(3) * q]
        }
    }
}

/// Scales each row to unit max-norm, then each column: positive factors,
/// so the determinant keeps its sign and stays of order one.
fn normalise<const N: usize>(g: &mut [[f64; N]; N]) {
    for row in g.iter_mut() {
        let s = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if s > 0.0 {
            row.iter_mut().for_each(|v| *v /= s);
        }
    }
    for j in 0..N {
        let s = g.iter().fold(0.0f64, |m, r| m.max(r[j].abs()));
        if s > 0.0 {
            g.iter_mut().for_each(|r| r[j] /= s);
        }
    }
}

fn det3(g: &[[f64; 3]; 3]) -> f64 {
    g[0][0] * (g[1][1] * g[2][2] - g[1][2] * g[2][1])
        - g[0][1] * (g[1][0] * g[2][2] - g[1][2] * g[2][0])
        + g[0][2] * (g[1][0] * g[2][1] - g[1][1] * g[2][0])
}

/// Bisection on a bracketed sign change, to the last representable bit.
fn bisect(f: &impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, mut f_lo: f64) -> f64 {
    if f_lo == 0.0 {
        return lo;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let f_mid = f(mid);
        if f_mid == 0.0 {
            return mid;
        }
        if f_mid.signum() == f_lo.signum() {
            lo = mid;
            f_lo = f_mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(thickness: f64) -> Plate {
        Plate {
            length: 1.0,
            width: 1.0,
            thickness,
            youngs_modulus: 2.0e11,
            poisson_ratio: 0.3,
            density: 7850.0,
        }
    }

    /// `lambda = omega a^2 sqrt(rho h / D)`.
    fn leissa_parameter(p: &Plate, omega: f64) -> f64 {
        omega * p.length.powi(2) * (p.density * p.thickness / p.bending_stiffness()).sqrt()
    }

    #[test]
    fn kirchhoff_matches_leissa_sfsf_square() {
        // Leissa, Vibration of Plates (NASA SP-160, 1969), SS-F-SS-F square
        // plate, nu = 0.3: 9.631, 16.135, 36.726, 38.945, 46.738.
        let p = square(0.01);
        let scale = (p.bending_stiffness() / (p.density * p.thickness)).sqrt();
        let modes = p.natural_frequencies(Theory::Kirchhoff, 60.0 * scale, 4, 3000);
        let got: Vec<f64> = modes
            .iter()
            .map(|m| leissa_parameter(&p, m.omega))
            .collect();
        for (g, e) in got.iter().zip([9.631, 16.135, 36.726, 38.945, 46.738]) {
            assert!((g - e).abs() < 2e-3 * e, "{got:?}");
        }
        assert_eq!((modes[0].m, modes[0].symmetry), (1, Symmetry::Symmetric));
        assert_eq!(
            (modes[1].m, modes[1].symmetry),
            (1, Symmetry::Antisymmetric)
        );
    }

    #[test]
    fn mindlin_tends_to_kirchhoff_for_thin_plates() {
        // b / h = 1000. Shear and rotary inertia shift bending modes by
        // O((h / b)^2), but the free-edge boundary layer of the twisting
        // moment shifts the torsion-like modes by O(h / b): allow h / (2 b).
        let p = square(0.001);
        let scale = (p.bending_stiffness() / (p.density * p.thickness)).sqrt();
        let k = p.natural_frequencies(Theory::Kirchhoff, 60.0 * scale, 4, 3000);
        let m = p.natural_frequencies(Theory::Mindlin, 60.0 * scale, 4, 3000);
        assert_eq!(k.len(), m.len());
        for (a, b) in k.iter().zip(&m) {
            assert_eq!((a.m, a.symmetry), (b.m, b.symmetry));
            assert!(
                (a.omega - b.omega).abs() < 0.5e-3 * a.omega,
                "{a:?} vs {b:?}"
            );
        }
    }

    #[test]
    fn narrow_mindlin_plate_is_a_timoshenko_beam() {
        // b / L = 0.01, L / h = 8: shear matters (several % on mode 3), the
        // width does not.
        let p = Plate {
            length: 8.0,
            width: 0.08,
            thickness: 1.0,
            youngs_modulus: 3.0e10,
            poisson_ratio: 0.2,
            density: 2500.0,
        };
        let modes =
            p.natural_frequencies(Theory::Mindlin, 2.5 * timoshenko_beam_omega(&p, 3), 3, 4000);
        let bending: Vec<&LevyMode> = modes
            .iter()
            .filter(|m| m.symmetry == Symmetry::Symmetric)
            .collect();
        for m in 1..=3 {
            let plate = bending
                .iter()
                .find(|x| x.m == m)
                .expect("bending mode")
                .omega;
            let beam = timoshenko_beam_omega(&p, m);
            assert!(
                (plate - beam).abs() < 1e-3 * beam,
                "m = {m}: plate {plate}, beam {beam}"
            );
        }
    }

    #[test]
    fn narrow_strip_static_deflection_is_a_timoshenko_beam() {
        // Full uniform load on a narrow plate: 5 p L^4 / (384 E I) + p L^2 / (8 k G h).
        let p = Plate {
            length: 8.0,
            width: 0.08,
            thickness: 1.0,
            youngs_modulus: 3.0e10,
            poisson_ratio: 0.2,
            density: 2500.0,
        };
        let load = PatchLoad {
            x0: 0.0,
            x1: 8.0,
            y0: 0.0,
            y1: 0.08,
            pressure: 1.0e5,
        };
        let ei = p.youngs_modulus * p.thickness.powi(3) / 12.0;
        let beam = 5.0 * load.pressure * p.length.powi(4) / (384.0 * ei)
            + load.pressure * p.length.powi(2) / (8.0 * p.shear_stiffness());
        let w = p.static_deflection(&load, 4.0, 0.04, 401, 4);
        assert!((w + beam).abs() < 1e-3 * beam, "{w} vs {}", -beam);
    }

    #[test]
    fn off_centre_patch_responds_mirror_imaged() {
        // Mirroring the load about y = b/2 mirrors the deflection: checks the
        // split of cos(n pi y / b) into the two symmetry families.
        let p = Plate {
            length: 32.0,
            width: 13.0,
            thickness: 2.6,
            youngs_modulus: 3.451e10,
            poisson_ratio: 0.2,
            density: 2650.0,
        };
        let load = PatchLoad {
            x0: 10.0,
            x1: 12.0,
            y0: 2.0,
            y1: 4.5,
            pressure: 1.0e5,
        };
        let mirrored = PatchLoad {
            y0: 13.0 - 4.5,
            y1: 13.0 - 2.0,
            ..load
        };
        for (x, y) in [(16.0, 0.0), (8.0, 3.0), (11.0, 10.0)] {
            let a = load.static_deflection_probe(&p, x, y);
            let b = mirrored.static_deflection_probe(&p, x, 13.0 - y);
            assert!(a < 0.0 && (a - b).abs() < 1e-10 * a.abs(), "{a} vs {b}");
        }
    }

    impl PatchLoad {
        fn static_deflection_probe(&self, p: &Plate, x: f64, y: f64) -> f64 {
            p.static_deflection(self, x, y, 80, 80)
        }
    }
}
