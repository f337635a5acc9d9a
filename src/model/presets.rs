//! Named trains (docs/DESIGN-CHECKS.md, "HSLM-A" and "Real trains"): the ten
//! HSLM-A Universal Trains and two real trains as moving forces, two real
//! trains as sprung cars on the paper's car model.
//!
//! Sprung presets map onto tbis's car parameters (MODEL.md, "Wheel–rail
//! contact") without conversion: their sources give the "2D" values of both
//! sides summed, i.e. `k_s, c_s` per bogie, `k_p, c_p` per wheelset and `m_w`
//! one wheelset, which is what [`CarParameters`] holds; tbis then splits each
//! wheelset into two contact points carrying `k_p/2, c_p/2, m_w/2` and
//! `g (m_c/8 + m_t/4 + m_w/2)` each, so an axle carries
//! `g (m_c/4 + m_t/2 + m_w)` (ICE3: 152.06 kN, the source's value).

use super::train::{CarParameters, MovingAxle, Train};

/// kN in N.
const KN: f64 = 1e3;

/// What a preset is made of.
#[derive(Debug, Clone, PartialEq)]
pub enum PresetTrain {
    /// Constant axle forces, sorted by offset, the first at 0.
    MovingForces(Vec<MovingAxle>),
    /// Cars on the paper's 6-DOF model, `car_length` apart.
    Sprung {
        cars: Vec<CarParameters>,
        car_length: f64,
    },
}

/// A named train and where its values come from.
#[derive(Debug, Clone, PartialEq)]
pub struct Preset {
    pub name: &'static str,
    pub source: &'static str,
    pub train: PresetTrain,
}

impl Preset {
    /// The train model.
    pub fn train(&self) -> Train {
        match &self.train {
            PresetTrain::MovingForces(axles) => Train::MovingForces {
                axles: axles.clone(),
            },
            PresetTrain::Sprung { cars, car_length } => Train::sprung(cars, *car_length),
        }
    }

    /// `(offset behind the first axle m, static axle load N)` of every axle,
    /// front to rear (a sprung axle carries its two contact points).
    pub fn axle_loads(&self) -> Vec<(f64, f64)> {
        let points = self.train().contact_points();
        points
            .chunks(2)
            .map(|pair| (pair[0].offset, pair.iter().map(|p| p.static_force).sum()))
            .collect()
    }
}

/// The HSLM-A trains' parameters: `(N coaches, D coach length m, d bogie
/// axle spacing m, P axle force kN)`, EN 1991-2:2003 Table 6.3.
pub const HSLM_A: [(usize, f64, f64, f64); 10] = [
    (18, 18.0, 2.0, 170.0),
    (17, 19.0, 3.5, 200.0),
    (16, 20.0, 2.0, 180.0),
    (15, 21.0, 3.0, 190.0),
    (14, 22.0, 2.0, 170.0),
    (13, 23.0, 2.0, 180.0),
    (13, 24.0, 2.0, 190.0),
    (12, 25.0, 2.5, 190.0),
    (11, 26.0, 2.0, 210.0),
    (11, 27.0, 2.0, 210.0),
];

const HSLM_SOURCE: &str = "EN 1991-2:2003 6.4.6.1.1, Table 6.3, Fig. 6.12 (HSLM-A)";
const IAPF_SOURCE: &str = "Spanish IAPF Annex C.2, as coded in xcfem/xc IAPF_rail_load_models.py";
const ICE3_SOURCE: &str = "ICE3 / Velaro E (AVE S103) after Goicolea (2014), values of \
     DanielCanteroNTNU/TTB-2D TrainProp; per bogie and per wheelset as tbis's car parameters";
const SHINKANSEN_SOURCE: &str = "Shinkansen 300 car after Wu and Yang (2003), values of \
     DanielCanteroNTNU/TTB-2D TrainProp; 16 cars (the 300 series formation); per bogie and \
     per wheelset as tbis's car parameters";

/// Every preset name, in listing order.
pub const NAMES: [&str; 14] = [
    "HSLM-A1",
    "HSLM-A2",
    "HSLM-A3",
    "HSLM-A4",
    "HSLM-A5",
    "HSLM-A6",
    "HSLM-A7",
    "HSLM-A8",
    "HSLM-A9",
    "HSLM-A10",
    "ICE2",
    "Talgo-350",
    "ICE3",
    "Shinkansen-300",
];

/// Every preset, in [`NAMES`] order.
pub fn all() -> Vec<Preset> {
    NAMES.iter().filter_map(|n| preset(n)).collect()
}

/// The preset of that exact name.
pub fn preset(name: &str) -> Option<Preset> {
    if let Some(i) = name
        .strip_prefix("HSLM-A")
        .and_then(|i| i.parse::<usize>().ok())
        .filter(|i| (1..=10).contains(i) && name == format!("HSLM-A{i}"))
    {
        let (n, d_coach, d_bogie, p) = HSLM_A[i - 1];
        return Some(Preset {
            name: NAMES[i - 1],
            source: HSLM_SOURCE,
            train: PresetTrain::MovingForces(hslm_a(n, d_coach, d_bogie, p * KN)),
        });
    }
    let (name, source, train) = match name {
        "ICE2" => ("ICE2", IAPF_SOURCE, PresetTrain::MovingForces(ice2())),
        "Talgo-350" => (
            "Talgo-350",
            IAPF_SOURCE,
            PresetTrain::MovingForces(talgo_350()),
        ),
        "ICE3" => ("ICE3", ICE3_SOURCE, ice3()),
        "Shinkansen-300" => ("Shinkansen-300", SHINKANSEN_SOURCE, shinkansen_300()),
        _ => return None,
    };
    Some(Preset {
        name,
        source,
        train,
    })
}

/// Whether `name` is an HSLM-A train (its coach length is the `D` of the
/// resonance speeds `v_i = n0 D / i`).
pub fn hslm_coach_length(name: &str) -> Option<f64> {
    let i = NAMES[..10].iter().position(|n| *n == name)?;
    Some(HSLM_A[i].1)
}

/// HSLM-A layout (EN 1991-2:2003 Fig. 6.12; docs/DESIGN-CHECKS.md): power car
/// axles 0, 3, 14, 17; coupling `c0 = 17 + 3.525/2`; the leading end coach's
/// outer bogie at 20.525 and 20.525 + d; N + 1 shared bogies centred at
/// `c0 + i D`, i = 1..N+1, axles at centre ∓ d/2; the mirror image of the
/// front end about `Lt / 2`, `Lt = 37.525 + (N + 2) D`. 2N + 14 axles of `force`.
pub fn hslm_a(coaches: usize, coach_length: f64, bogie_axles: f64, force: f64) -> Vec<MovingAxle> {
    let total = 37.525 + (coaches + 2) as f64 * coach_length;
    let coupling = 17.0 + 3.525 / 2.0;
    let front = [0.0, 3.0, 14.0, 17.0, 20.525, 20.525 + bogie_axles];
    let mut offsets: Vec<f64> = front.to_vec();
    for i in 1..=coaches + 1 {
        let centre = coupling + i as f64 * coach_length;
        offsets.extend([centre - bogie_axles / 2.0, centre + bogie_axles / 2.0]);
    }
    offsets.extend(front.iter().rev().map(|x| total - x));
    axles(offsets, force)
}

/// ICE2, 56 axles (IAPF Annex C.2): power cars of 195 kN axles at 0, 3.00,
/// 11.46, 14.46 and mirrored to end at 350.52 m; 12 coaches of 26.4 m with
/// 112 kN axles at 19.31, 21.81, 38.31, 40.81 + 26.4 k.
fn ice2() -> Vec<MovingAxle> {
    let last = 350.52;
    let power = [0.0, 3.0, 11.46, 14.46];
    let mut list: Vec<MovingAxle> = axles(power.to_vec(), 195.0 * KN);
    list.extend(axles(power.iter().map(|x| last - x).collect(), 195.0 * KN));
    let coach: Vec<f64> = (0..12)
        .flat_map(|k| [19.31, 21.81, 38.31, 40.81].map(|x| x + 26.4 * k as f64))
        .collect();
    list.extend(axles(coach, 112.0 * KN));
    list.sort_by(|a, b| a.offset.total_cmp(&b.offset));
    list
}

/// Talgo 350, 40 axles of 170 kN (IAPF Annex C.2): per unit, power car axles
/// 0, 2.65, 11.00, 13.65; single axles 19.13, then 28.10 + 13.14 k up to
/// 146.36, then 155.33; power car 160.80, 163.45, 171.80, 174.45; the second
/// unit starts at 181.60.
fn talgo_350() -> Vec<MovingAxle> {
    let mut unit = vec![0.0, 2.65, 11.0, 13.65, 19.13];
    unit.extend((0..10).map(|k| 28.10 + 13.14 * k as f64));
    unit.extend([155.33, 160.80, 163.45, 171.80, 174.45]);
    let offsets = unit
        .iter()
        .copied()
        .chain(unit.iter().map(|x| x + 181.60))
        .collect();
    axles(offsets, 170.0 * KN)
}

/// ICE3 / Velaro E, 8 cars 24.775 m apart (docs/DESIGN-CHECKS.md): cars 1–3
/// and 6–8 of 47,800 kg, cars 4 and 5 of 41,200 kg; axles of car k at
/// `[0, 2.5, 17.375, 19.875] + 24.775 (k - 1)` m.
fn ice3() -> PresetTrain {
    let end = CarParameters {
        m_c: 47_800.0,
        j_c: 1_957_888.0,
        m_t: 3_500.0,
        j_t: 1_715.0,
        m_w: 1_800.0,
        k_s: 0.70e6,
        c_s: 40e3,
        k_p: 2.4e6,
        c_p: 20e3,
        l_c: 17.375 / 2.0,
        l_t: 2.5 / 2.0,
    };
    let middle = CarParameters {
        m_c: 41_200.0,
        j_c: 1_687_552.0,
        j_t: 1_372.0,
        ..end
    };
    let cars = (1..=8)
        .map(|k| if k == 4 || k == 5 { middle } else { end })
        .collect();
    PresetTrain::Sprung {
        cars,
        car_length: 24.775,
    }
}

/// Shinkansen 300, 16 identical cars of 25 m (docs/DESIGN-CHECKS.md).
fn shinkansen_300() -> PresetTrain {
    let car = CarParameters {
        m_c: 41_750.0,
        j_c: 2.08e6,
        m_t: 3_040.0,
        j_t: 3_930.0,
        m_w: 1_780.0,
        k_s: 0.53e6,
        c_s: 90.2e3,
        k_p: 1.18e6,
        c_p: 39.2e3,
        l_c: 17.5 / 2.0,
        l_t: 2.5 / 2.0,
    };
    PresetTrain::Sprung {
        cars: vec![car; 16],
        car_length: 25.0,
    }
}

fn axles(offsets: Vec<f64>, force: f64) -> Vec<MovingAxle> {
    offsets
        .into_iter()
        .map(|offset| MovingAxle { offset, force })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::train::{GRAVITY, Train};

    fn moving(name: &str) -> Vec<MovingAxle> {
        match preset(name).unwrap().train {
            PresetTrain::MovingForces(a) => a,
            PresetTrain::Sprung { .. } => panic!("{name} is sprung"),
        }
    }

    /// First-last axle lengths of EN 1991-2 Table 6.3 as docs/DESIGN-CHECKS.md lists them.
    const HSLM_LENGTHS: [f64; 10] = [
        397.525, 398.525, 397.525, 394.525, 389.525, 382.525, 397.525, 387.525, 375.525, 388.525,
    ];

    #[test]
    fn hslm_a_trains_have_2n_plus_14_axles_the_table_lengths_and_are_symmetric() {
        for (i, &(n, d_coach, _, p)) in HSLM_A.iter().enumerate() {
            let a = moving(NAMES[i]);
            assert_eq!(a.len(), 2 * n + 14, "{}", NAMES[i]);
            let length = a.last().unwrap().offset;
            assert!(
                (length - HSLM_LENGTHS[i]).abs() < 1e-9,
                "{}: {length}",
                NAMES[i]
            );
            assert!((length - (37.525 + (n + 2) as f64 * d_coach)).abs() < 1e-9);
            assert_eq!(a[0].offset, 0.0);
            for (front, back) in a.iter().zip(a.iter().rev()) {
                assert!((front.offset - (length - back.offset)).abs() < 1e-9);
            }
            assert!(a.windows(2).all(|w| w[0].offset < w[1].offset));
            assert!(a.iter().all(|x| x.force == p * 1e3));
            assert_eq!(hslm_coach_length(NAMES[i]), Some(d_coach));
        }
    }

    #[test]
    fn hslm_a_offsets_are_those_of_the_fig_6_12_layout() {
        // Written out independently from the layout text for A1 (N 18, D 18,
        // d 2) and A2 (N 17, D 19, d 3.5): sorted, so the interleaving is checked too.
        for (name, n, big_d, d) in [("HSLM-A1", 18, 18.0, 2.0), ("HSLM-A2", 17, 19.0, 3.5)] {
            let lt = 37.525 + (n as f64 + 2.0) * big_d;
            let c0 = 18.7625;
            let mut expected = vec![0.0, 3.0, 14.0, 17.0, 20.525, 20.525 + d];
            for i in 1..=(n + 1) {
                let c = c0 + i as f64 * big_d;
                expected.push(c - d / 2.0);
                expected.push(c + d / 2.0);
            }
            expected.extend([
                lt - 20.525 - d,
                lt - 20.525,
                lt - 17.0,
                lt - 14.0,
                lt - 3.0,
                lt,
            ]);
            let got = moving(name);
            assert_eq!(got.len(), expected.len());
            for (g, e) in got.iter().zip(&expected) {
                assert!((g.offset - e).abs() < 1e-9, "{name}: {} vs {e}", g.offset);
            }
        }
        // Spot values of A1: the first shared bogie centre is c0 + D = 36.7625 m.
        let a1 = moving("HSLM-A1");
        assert!((a1[6].offset - 35.7625).abs() < 1e-9);
        assert!((a1[7].offset - 37.7625).abs() < 1e-9);
    }

    #[test]
    fn real_moving_force_trains_match_the_iapf_totals() {
        let ice2 = moving("ICE2");
        assert_eq!(ice2.len(), 56);
        assert!((ice2.last().unwrap().offset - 350.52).abs() < 1e-9);
        let total: f64 = ice2.iter().map(|a| a.force).sum();
        assert!((total - 6_936e3).abs() < 1e-6);
        let talgo = moving("Talgo-350");
        assert_eq!(talgo.len(), 40);
        assert!((talgo.last().unwrap().offset - 356.05).abs() < 1e-9);
        assert!(talgo.iter().any(|a| (a.offset - 146.36).abs() < 1e-9));
        let total: f64 = talgo.iter().map(|a| a.force).sum();
        assert!((total - 6_800e3).abs() < 1e-6);
        assert!(talgo.windows(2).all(|w| w[0].offset < w[1].offset));
    }

    #[test]
    fn ice3_axles_and_static_loads_are_those_of_the_source() {
        let PresetTrain::Sprung { cars, car_length } = preset("ICE3").unwrap().train else {
            panic!("ICE3 is sprung");
        };
        let train = Train::sprung(&cars, car_length);
        let offsets = train.axle_offsets();
        assert_eq!(offsets.len(), 32);
        for k in 0..8 {
            for (j, x) in [0.0, 2.5, 17.375, 19.875].iter().enumerate() {
                assert!((offsets[4 * k + j] - (x + 24.775 * k as f64)).abs() < 1e-9);
            }
        }
        // Two contact points per axle: the source's static axle loads.
        let points = train.contact_points();
        let axle = |i: usize| points[2 * i].static_force + points[2 * i + 1].static_force;
        assert!((axle(0) - 152.06e3).abs() < 10.0, "{}", axle(0));
        assert!((axle(12) - 135.87e3).abs() < 10.0, "{}", axle(12));
        let mass: f64 = cars.iter().map(|c| c.total_mass()).sum();
        assert!((train.weight() - GRAVITY * mass).abs() < 1e-6 * train.weight());
    }

    #[test]
    fn every_name_resolves_and_others_do_not() {
        assert_eq!(all().len(), NAMES.len());
        for name in ["HSLM-A0", "HSLM-A11", "HSLM-A01", "hslm-a1", "ICE4", ""] {
            assert!(preset(name).is_none(), "{name}");
        }
        let PresetTrain::Sprung { cars, car_length } = preset("Shinkansen-300").unwrap().train
        else {
            panic!("sprung");
        };
        assert_eq!((cars.len(), car_length), (16, 25.0));
    }
}
