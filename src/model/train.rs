//! The train: 6-DOF sprung cars (paper Eqs. 2–5) or constant moving axle forces.
//!
//! Sign convention (MODEL.md, Train): every body pitches nose-up positive and the
//! front of a car points in the direction of travel (+x), so a point at lever arm
//! `a` (positive forward) on a body moves by `z + a * phi`. This agrees with the
//! primary-suspension terms of paper Eq. (53); paper Eq. (4) as printed has the
//! carbody pitched the other way, which flips the sign of its `(phi_c, z_t)` terms
//! (see `car_stiffness_matches_paper_eq4_up_to_carbody_pitch_sign`).

use nalgebra::{DMatrix, SMatrix};

/// Gravitational acceleration (MODEL.md, Wheel–rail contact), m/s².
pub const GRAVITY: f64 = 9.81;

/// A 6×6 car matrix over `[z_c, phi_c, z_t1, phi_t1, z_t2, phi_t2]`.
pub type CarMatrix = SMatrix<f64, 6, 6>;

/// Vehicle DOFs per car (paper Eq. 2).
pub const CAR_DOFS: usize = 6;

/// Parameters of one car (paper Table 2); `k_s, c_s` per bogie, `k_p, c_p` per
/// wheelset, `m_w` one wheelset, `l_c` half the bogie-centre distance, `l_t`
/// half the axle base. SI units.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CarParameters {
    pub m_c: f64,
    pub j_c: f64,
    pub m_t: f64,
    pub j_t: f64,
    pub m_w: f64,
    pub k_s: f64,
    pub c_s: f64,
    pub k_p: f64,
    pub c_p: f64,
    pub l_c: f64,
    pub l_t: f64,
}

impl CarParameters {
    /// The paper's motor car (Table 2).
    pub const MOTOR: Self = Self {
        m_c: 4.4e4,
        j_c: 2.7e6,
        m_t: 2.4e3,
        j_t: 2.2e3,
        m_w: 1.2e3,
        k_s: 6e5,
        c_s: 8e4,
        k_p: 1.4e6,
        c_p: 8e4,
        l_c: 8.6875,
        l_t: 1.25,
    };

    /// The paper's trailer car (Table 2).
    pub const TRAILER: Self = Self {
        m_c: 4.8e4,
        j_c: 2.7e6,
        m_t: 3.2e3,
        j_t: 7.2e3,
        m_w: 1.2e3,
        k_s: 8e5,
        c_s: 9e4,
        k_p: 2.08e6,
        c_p: 6e4,
        l_c: 8.6875,
        l_t: 1.25,
    };

    /// Total mass the car puts on the track, `m_c + 2 m_t + 4 m_w`, kg.
    pub fn total_mass(&self) -> f64 {
        self.m_c + 2.0 * self.m_t + 4.0 * self.m_w
    }

    /// Static force of one contact point (one wheelset, one rail), MODEL.md:
    /// `P = g (m_c/8 + m_t/4 + m_w/2)`; the 8 points of a car carry its weight.
    pub fn static_contact_force(&self) -> f64 {
        GRAVITY * (self.m_c / 8.0 + self.m_t / 4.0 + self.m_w / 2.0)
    }

    /// `M_v = diag(m_c, J_c, m_t, J_t, m_t, J_t)`, paper Eq. (3).
    pub fn mass_matrix(&self) -> CarMatrix {
        CarMatrix::from_diagonal(&nalgebra::Vector6::new(
            self.m_c, self.j_c, self.m_t, self.j_t, self.m_t, self.j_t,
        ))
    }

    /// `K_v`, paper Eq. (4) with nose-up carbody pitch (module docs), built from
    /// the springs themselves: each secondary spring joins a carbody point at
    /// `±l_c` to a bogie centre, each primary spring a bogie point at `±l_t` to a
    /// rigid, fixed wheelset.
    pub fn stiffness_matrix(&self) -> CarMatrix {
        suspension_matrix(self.k_s, self.k_p, self.l_c, self.l_t)
    }

    /// `C_v`: `K_v` with `c_s, c_p` in place of `k_s, k_p` (paper, below Eq. 4).
    pub fn damping_matrix(&self) -> CarMatrix {
        suspension_matrix(self.c_s, self.c_p, self.l_c, self.l_t)
    }
}

/// Sum of `s s^T * coefficient` over the suspension elements of one car.
fn suspension_matrix(secondary: f64, primary: f64, l_c: f64, l_t: f64) -> CarMatrix {
    let mut k = CarMatrix::zeros();
    let mut add = |s: [f64; 6], coefficient: f64| {
        let s = nalgebra::Vector6::from(s);
        k += s * s.transpose() * coefficient;
    };
    // Secondary suspension: carbody point above bogie j minus bogie centre.
    add([1.0, l_c, -1.0, 0.0, 0.0, 0.0], secondary);
    add([1.0, -l_c, 0.0, 0.0, -1.0, 0.0], secondary);
    // Primary suspension against a fixed wheelset (the wheelset's own motion
    // enters through the contact coupling).
    for bogie in 0..2 {
        for lever in [l_t, -l_t] {
            let mut s = [0.0; 6];
            s[2 + 2 * bogie] = 1.0;
            s[3 + 2 * bogie] = lever;
            add(s, primary);
        }
    }
    k
}

/// One car of a sprung train and where it sits in the formation.
#[derive(Debug, Clone, PartialEq)]
pub struct Car {
    pub params: CarParameters,
    /// Distance of the car centre behind the first axle of the train, m.
    pub centre_offset: f64,
}

/// Which rail a contact point runs on (`track.rail_y[0]` is left, `[1]` right).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rail {
    Left,
    Right,
}

impl Rail {
    pub const BOTH: [Rail; 2] = [Rail::Left, Rail::Right];

    pub fn index(self) -> usize {
        match self {
            Rail::Left => 0,
            Rail::Right => 1,
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Rail::Left => "left",
            Rail::Right => "right",
        }
    }
}

/// The bogie point a contact point's primary suspension hangs from:
/// displacement `u_v[z_dof] + lever * u_v[phi_dof]` (global train DOFs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BogieAttachment {
    pub car: usize,
    pub z_dof: usize,
    pub phi_dof: usize,
    pub lever: f64,
}

/// One wheel on one rail (MODEL.md, Wheel–rail contact): half a wheelset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPoint {
    /// Distance behind the first axle, m.
    pub offset: f64,
    /// Axle number from the front, 0-based.
    pub axle: usize,
    pub rail: Rail,
    /// `None` for a moving force (no vehicle DOFs).
    pub bogie: Option<BogieAttachment>,
    /// `k_p / 2`, N/m.
    pub stiffness: f64,
    /// `c_p / 2`, N s/m.
    pub damping: f64,
    /// `m_w / 2`, kg: moves with the rail at the contact point.
    pub wheel_mass: f64,
    /// Static downward force carried by this point, N (positive down).
    pub static_force: f64,
}

/// A train: sprung cars or a list of constant axle forces.
#[derive(Debug, Clone, PartialEq)]
pub enum Train {
    Sprung { cars: Vec<Car> },
    MovingForces { axles: Vec<MovingAxle> },
}

/// A constant vertical axle force of the moving-load model, split equally
/// between the two rails (MODEL.md, Moving forces).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovingAxle {
    /// Distance behind the first axle, m.
    pub offset: f64,
    /// Downward force, N.
    pub force: f64,
}

impl Train {
    /// A formation of cars of `car_length` (MODEL.md, Geometry of the axles):
    /// car `i` has its centre at `-(l_c + l_t) - i * car_length` relative to the
    /// first axle, where `l_c, l_t` are those of the front car.
    pub fn sprung(cars: &[CarParameters], car_length: f64) -> Self {
        let lead = cars.first().map_or(0.0, |c| c.l_c + c.l_t);
        Train::Sprung {
            cars: cars
                .iter()
                .enumerate()
                .map(|(i, &params)| Car {
                    params,
                    centre_offset: lead + i as f64 * car_length,
                })
                .collect(),
        }
    }

    /// The paper's formation of `n >= 2` cars: motor, `n - 2` trailers, motor.
    pub fn paper_formation(n: usize) -> Vec<CarParameters> {
        (0..n)
            .map(|i| {
                if i == 0 || i + 1 == n {
                    CarParameters::MOTOR
                } else {
                    CarParameters::TRAILER
                }
            })
            .collect()
    }

    /// Number of vehicle DOFs (6 per car, none for moving forces).
    pub fn dofs(&self) -> usize {
        match self {
            Train::Sprung { cars } => CAR_DOFS * cars.len(),
            Train::MovingForces { .. } => 0,
        }
    }

    pub fn car_count(&self) -> usize {
        match self {
            Train::Sprung { cars } => cars.len(),
            Train::MovingForces { .. } => 0,
        }
    }

    /// Axle offsets behind the first axle, front to rear.
    pub fn axle_offsets(&self) -> Vec<f64> {
        let mut offsets: Vec<f64> = match self {
            Train::Sprung { cars } => cars
                .iter()
                .flat_map(|car| {
                    let p = car.params;
                    [p.l_c + p.l_t, p.l_c - p.l_t, -p.l_c + p.l_t, -p.l_c - p.l_t]
                        .map(|ahead| car.centre_offset - ahead)
                })
                .collect(),
            Train::MovingForces { axles } => axles.iter().map(|a| a.offset).collect(),
        };
        offsets.sort_by(f64::total_cmp);
        offsets
    }

    /// Distance from the first to the last axle, m.
    pub fn axle_span(&self) -> f64 {
        let offsets = self.axle_offsets();
        match (offsets.first(), offsets.last()) {
            (Some(first), Some(last)) => last - first,
            _ => 0.0,
        }
    }

    /// Every wheel–rail contact point, front axle first, left rail before right.
    pub fn contact_points(&self) -> Vec<ContactPoint> {
        let mut points = Vec::new();
        match self {
            Train::Sprung { cars } => {
                for (c, car) in cars.iter().enumerate() {
                    let p = car.params;
                    for bogie in 0..2 {
                        let bogie_ahead = if bogie == 0 { p.l_c } else { -p.l_c };
                        for lever in [p.l_t, -p.l_t] {
                            let offset = car.centre_offset - bogie_ahead - lever;
                            for rail in Rail::BOTH {
                                points.push(ContactPoint {
                                    offset,
                                    axle: 0,
                                    rail,
                                    bogie: Some(BogieAttachment {
                                        car: c,
                                        z_dof: CAR_DOFS * c + 2 + 2 * bogie,
                                        phi_dof: CAR_DOFS * c + 3 + 2 * bogie,
                                        lever,
                                    }),
                                    stiffness: p.k_p / 2.0,
                                    damping: p.c_p / 2.0,
                                    wheel_mass: p.m_w / 2.0,
                                    static_force: p.static_contact_force(),
                                });
                            }
                        }
                    }
                }
            }
            Train::MovingForces { axles } => {
                for axle in axles {
                    for rail in Rail::BOTH {
                        points.push(ContactPoint {
                            offset: axle.offset,
                            axle: 0,
                            rail,
                            bogie: None,
                            stiffness: 0.0,
                            damping: 0.0,
                            wheel_mass: 0.0,
                            static_force: axle.force / 2.0,
                        });
                    }
                }
            }
        }
        points.sort_by(|a, b| {
            a.offset
                .total_cmp(&b.offset)
                .then(a.rail.index().cmp(&b.rail.index()))
        });
        for (i, point) in points.iter_mut().enumerate() {
            point.axle = i / 2;
        }
        points
    }

    /// Block-diagonal train matrices `(M_vv, C_vv, K_vv)`, paper Eq. (5).
    pub fn matrices(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let n = self.dofs();
        let mut m = DMatrix::zeros(n, n);
        let mut c = DMatrix::zeros(n, n);
        let mut k = DMatrix::zeros(n, n);
        if let Train::Sprung { cars } = self {
            for (i, car) in cars.iter().enumerate() {
                let o = CAR_DOFS * i;
                m.view_mut((o, o), (6, 6))
                    .copy_from(&car.params.mass_matrix());
                c.view_mut((o, o), (6, 6))
                    .copy_from(&car.params.damping_matrix());
                k.view_mut((o, o), (6, 6))
                    .copy_from(&car.params.stiffness_matrix());
            }
        }
        (m, c, k)
    }

    /// Total static weight on the track, N.
    pub fn weight(&self) -> f64 {
        self.contact_points().iter().map(|p| p.static_force).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn car_stiffness_matches_paper_eq4_up_to_carbody_pitch_sign() {
        let p = CarParameters::MOTOR;
        let (ks, kp, lc, lt) = (p.k_s, p.k_p, p.l_c, p.l_t);
        // Paper Eq. (4) as printed.
        #[rustfmt::skip]
        let printed = CarMatrix::from_row_slice(&[
            2.0 * ks, 0.0, -ks, 0.0, -ks, 0.0,
            0.0, 2.0 * ks * lc * lc, ks * lc, 0.0, -ks * lc, 0.0,
            -ks, ks * lc, 2.0 * kp + ks, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 2.0 * kp * lt * lt, 0.0, 0.0,
            -ks, -ks * lc, 0.0, 0.0, 2.0 * kp + ks, 0.0,
            0.0, 0.0, 0.0, 0.0, 0.0, 2.0 * kp * lt * lt,
        ]);
        // Flip phi_c: T = diag(1, -1, 1, 1, 1, 1), T K T.
        let t = CarMatrix::from_diagonal(&nalgebra::Vector6::new(1.0, -1.0, 1.0, 1.0, 1.0, 1.0));
        let expected = t * printed * t;
        let built = p.stiffness_matrix();
        assert!((built - expected).abs().max() <= 1e-9 * expected.abs().max());
    }

    #[test]
    fn pitched_carbody_on_rigid_track_compresses_front_secondary_spring() {
        // Carbody nose-up by phi, bogies held: the front secondary spring stretches
        // by l_c*phi, pulling the front bogie up (positive force on z_t1) and the rear down.
        let p = CarParameters::TRAILER;
        let phi = 1e-3;
        let u = nalgebra::Vector6::new(0.0, phi, 0.0, 0.0, 0.0, 0.0);
        let f = p.stiffness_matrix() * u; // restoring forces are -f
        assert!((-f[2] - p.k_s * p.l_c * phi).abs() < 1e-9);
        assert!((-f[4] + p.k_s * p.l_c * phi).abs() < 1e-9);
        // No net vertical force on the carbody from a pure pitch.
        assert!(f[0].abs() < 1e-9);
    }

    #[test]
    fn contact_points_carry_the_train_weight_and_sit_where_model_md_says() {
        let train = Train::sprung(&Train::paper_formation(4), 25.0);
        let points = train.contact_points();
        assert_eq!(points.len(), 32);
        let weight: f64 = Train::paper_formation(4)
            .iter()
            .map(|c| GRAVITY * c.total_mass())
            .sum();
        assert!((train.weight() - weight).abs() < 1e-6 * weight);
        assert!(points[0].offset.abs() < 1e-12);
        // First car: axles at 0, 2 l_t, 2 l_c, 2 l_c + 2 l_t behind the first axle.
        let offsets = train.axle_offsets();
        let expected = [0.0, 2.5, 17.375, 19.875, 25.0];
        for (o, e) in offsets.iter().zip(expected) {
            assert!((o - e).abs() < 1e-12, "{offsets:?}");
        }
        assert!((train.axle_span() - (75.0 + 19.875)).abs() < 1e-12);
        // The front wheelset hangs from the front bogie at +l_t.
        let b = points[0].bogie.unwrap();
        assert_eq!((b.z_dof, b.phi_dof), (2, 3));
        assert!((b.lever - 1.25).abs() < 1e-12);
    }
}
