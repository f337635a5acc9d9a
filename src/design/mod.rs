//! The design rules of a dynamic check of a railway bridge (docs/DESIGN-CHECKS.md):
//! damping, the acceleration band, the dynamic factors, when a dynamic
//! analysis is required, and the limits the peaks are compared with.
//!
//! Each rule returns a [`Ruled`] value naming its clause and whether the
//! value is confirmed from a public source (`[C]`) or taken from the
//! standard's text as commonly quoted (`[R]`, `confirmed: false`). Clauses are
//! those of the [`Edition`] (today only EN 1991-2:2003 with EN 1990 Annex
//! A2:2005; the 2023/2024 editions renumber the same material).

use serde::{Deserialize, Serialize};

/// A rule set by the edition of the standards it follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Edition {
    /// EN 1991-2:2003 with EN 1990:2002 Annex A2:2005.
    #[default]
    #[serde(rename = "EN 1991-2:2003")]
    En1991_2_2003,
}

/// Bridge types of EN 1991-2:2003 Table 6.6.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BridgeType {
    SteelComposite,
    #[default]
    PrestressedConcrete,
    /// Filler beam and reinforced concrete.
    ReinforcedConcrete,
}

/// Track types of EN 1990 A2.4.4.2.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackType {
    #[default]
    Ballasted,
    DirectFastening,
}

/// A value and the rule it comes from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ruled<T> {
    pub value: T,
    pub clause: &'static str,
    /// false where docs/DESIGN-CHECKS.md tags the rule [R] (unverified).
    pub confirmed: bool,
}

fn ruled<T>(value: T, clause: &'static str, confirmed: bool) -> Ruled<T> {
    Ruled {
        value,
        clause,
        confirmed,
    }
}

/// Lower bound of the modal damping ratio (a ratio, not %) of a span of
/// `span` m: EN 1991-2:2003 6.4.6.3.1, Table 6.6 [C]. The same for every mode.
pub fn damping_lower_bound(_edition: Edition, bridge: BridgeType, span: f64) -> Ruled<f64> {
    let short = (20.0 - span).max(0.0);
    let percent = match bridge {
        BridgeType::SteelComposite => 0.5 + 0.125 * short,
        BridgeType::PrestressedConcrete => 1.0 + 0.07 * short,
        BridgeType::ReinforcedConcrete => 1.5 + 0.07 * short,
    };
    ruled(percent / 100.0, "EN 1991-2:2003 6.4.6.3.1, Table 6.6", true)
}

/// Additional damping ratio `Δζ` for moving-force runs of spans shorter
/// than 30 m (standing in for the vehicle–bridge interaction), zero from
/// 30 m: EN 1991-2:2003 6.4.6.3.1(4), Eq. (6.13); the formula is [C], the
/// rule [R].
pub fn additional_damping(_edition: Edition, span: f64) -> Ruled<f64> {
    let l = span;
    let percent = if l < 30.0 {
        (0.0187 * l - 0.00064 * l * l) / (1.0 - 0.0441 * l - 0.0044 * l * l + 0.000255 * l.powi(3))
    } else {
        0.0
    };
    ruled(
        percent.max(0.0) / 100.0,
        "EN 1991-2:2003 6.4.6.3.1(4), Eq. (6.13)",
        false,
    )
}

/// Highest frequency counted in the deck acceleration, Hz: the greater of
/// 30 Hz, 1.5 f1 and f3 (`f1`, `f3` the first and third bending
/// frequencies): EN 1990 A2:2005 A2.4.4.2.1(4)P [C].
pub fn acceleration_band(_edition: Edition, f1: f64, f3: f64) -> Ruled<f64> {
    ruled(
        30f64.max(1.5 * f1).max(f3),
        "EN 1990 A2:2005 A2.4.4.2.1(4)P",
        true,
    )
}

/// `φ'_dyn = max|y_dyn| / max|y_stat| - 1`, the same train's static response:
/// EN 1991-2:2003 6.4.6.5(3) [C]. `None` when the static peak is zero.
pub fn dynamic_factor(_edition: Edition, max_dynamic: f64, max_static: f64) -> Option<Ruled<f64>> {
    (max_static.abs() > 0.0).then(|| {
        ruled(
            max_dynamic.abs() / max_static.abs() - 1.0,
            "EN 1991-2:2003 6.4.6.5(3)",
            true,
        )
    })
}

/// Track irregularity allowance `φ''` of a determinant length `l_phi` (m),
/// first frequency `n0` (Hz), speed `v` (m/s): `(a/100) [56 exp(-(L/10)²)
/// + 50 (L n0/80 - 1) exp(-(L/20)²)]`, at least 0, `a = min(v/22, 1)`:
/// EN 1991-2:2003 Annex C [C]; it enters [`dynamic_enhancement`].
pub fn irregularity_allowance(_edition: Edition, l_phi: f64, n0: f64, v: f64) -> Ruled<f64> {
    let a = (v / 22.0).min(1.0);
    let phi = a / 100.0
        * (56.0 * (-(l_phi / 10.0).powi(2)).exp()
            + 50.0 * (l_phi * n0 / 80.0 - 1.0) * (-(l_phi / 20.0).powi(2)).exp());
    ruled(phi.max(0.0), "EN 1991-2:2003 Annex C", true)
}

/// Factor on a train's static effect for its design value, `1 + φ'_dyn +
/// φ''/2` (`φ'_dyn` of [`dynamic_factor`], `φ''` of
/// [`irregularity_allowance`]): EN 1991-2:2003 6.4.6.5(3) [C].
pub fn dynamic_enhancement(_edition: Edition, phi_dyn: f64, phi_irregularity: f64) -> Ruled<f64> {
    ruled(
        1.0 + phi_dyn + phi_irregularity / 2.0,
        "EN 1991-2:2003 6.4.6.5(3)",
        true,
    )
}

/// Whether Fig. 6.10 alone requires a dynamic analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DynamicAnalysis {
    /// Line speed above 200 km/h.
    RequiredBySpeed,
    /// Span outside 4–100 m, where Fig. 6.10 gives no limits.
    RequiredOutsideFigure,
    /// `n0` outside the limits.
    RequiredByFrequency,
    /// Inside the limits at up to 200 km/h (the further branches of Fig. 6.9
    /// for continuous or unusual structures are not evaluated).
    NotRequired,
}

/// The Fig. 6.10 limits of `n0` (Hz) for a span of `span` m, `(lower,
/// upper)`: upper `94.76 L^-0.748`; lower `80/L` for 4–20 m, `23.58 L^-0.592`
/// for 20–100 m. EN 1991-2:2003 6.4.4, Fig. 6.10 [R]. `None` outside 4–100 m.
pub fn frequency_limits(_edition: Edition, span: f64) -> Option<Ruled<(f64, f64)>> {
    if !(4.0..=100.0).contains(&span) {
        return None;
    }
    let lower = if span <= 20.0 {
        80.0 / span
    } else {
        23.58 * span.powf(-0.592)
    };
    Some(ruled(
        (lower, 94.76 * span.powf(-0.748)),
        "EN 1991-2:2003 6.4.4, Fig. 6.10",
        false,
    ))
}

/// Whether a dynamic analysis is required (EN 1991-2:2003 6.4.4, Figs. 6.9
/// and 6.10 [R]), from the line speed (km/h), span (m) and `n0` (Hz).
pub fn dynamic_analysis(
    edition: Edition,
    line_speed_kmh: f64,
    span: f64,
    n0: f64,
) -> Ruled<DynamicAnalysis> {
    let clause = "EN 1991-2:2003 6.4.4, Figs. 6.9 and 6.10";
    let verdict = if line_speed_kmh > 200.0 {
        DynamicAnalysis::RequiredBySpeed
    } else {
        match frequency_limits(edition, span) {
            None => DynamicAnalysis::RequiredOutsideFigure,
            Some(l) if n0 < l.value.0 || n0 > l.value.1 => DynamicAnalysis::RequiredByFrequency,
            Some(_) => DynamicAnalysis::NotRequired,
        }
    };
    ruled(verdict, clause, false)
}

/// Peak vertical deck acceleration limit, m/s²: 3.5 on ballasted track [C],
/// 5.0 with direct fastening [R]. EN 1990 A2:2005 A2.4.4.2.1(4)P.
pub fn deck_acceleration_limit(_edition: Edition, track: TrackType) -> Ruled<f64> {
    let clause = "EN 1990 A2:2005 A2.4.4.2.1(4)P";
    match track {
        TrackType::Ballasted => ruled(3.5, clause, true),
        TrackType::DirectFastening => ruled(5.0, clause, false),
    }
}

/// Levels of passenger comfort by the carbody's vertical acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Comfort {
    VeryGood,
    Good,
    Acceptable,
    /// Above the acceptable level.
    Insufficient,
}

/// Carbody vertical acceleration levels `b_v`, m/s²: 1.0 very good, 1.3
/// good, 2.0 acceptable. EN 1990 A2:2005 A2.4.4.3, Table A2.9 [R].
pub fn comfort_levels(_edition: Edition) -> Ruled<[(Comfort, f64); 3]> {
    ruled(
        [
            (Comfort::VeryGood, 1.0),
            (Comfort::Good, 1.3),
            (Comfort::Acceptable, 2.0),
        ],
        "EN 1990 A2:2005 A2.4.4.3, Table A2.9",
        false,
    )
}

/// The comfort level of a peak carbody acceleration (m/s²).
pub fn comfort(edition: Edition, carbody_acceleration: f64) -> Ruled<Comfort> {
    let levels = comfort_levels(edition);
    let level = levels
        .value
        .iter()
        .find(|(_, limit)| carbody_acceleration.abs() <= *limit)
        .map_or(Comfort::Insufficient, |(c, _)| *c);
    ruled(level, levels.clause, levels.confirmed)
}

/// Length over which deck twist is measured, m (EN 1990 A2.4.4.2.2; the 3 m
/// base is [C], xcfem/xc).
pub const TWIST_BASE: f64 = 3.0;

/// Limit of the deck twist over [`TWIST_BASE`] between the two rails, m, by
/// line speed (km/h): 4.5 mm up to 120, 3.0 mm up to 200, 1.5 mm above.
/// EN 1990 A2:2005 A2.4.4.2.2, Table A2.7 [R].
pub fn twist_limit(_edition: Edition, line_speed_kmh: f64) -> Ruled<f64> {
    let mm = if line_speed_kmh <= 120.0 {
        4.5
    } else if line_speed_kmh <= 200.0 {
        3.0
    } else {
        1.5
    };
    ruled(mm / 1000.0, "EN 1990 A2:2005 A2.4.4.2.2, Table A2.7", false)
}

/// The default speeds of a check, km/h: 144 (40 m/s) up to 1.2 x the line
/// speed (the Maximum Design Speed) in `step` km/h steps, the last step
/// shortened to end at the maximum: EN 1991-2:2003 6.4.6.2 [R].
pub fn default_speeds(line_speed_kmh: f64, step: f64) -> Vec<f64> {
    let max = 1.2 * line_speed_kmh;
    let mut speeds = Vec::new();
    let mut i = 0usize;
    while 144.0 + i as f64 * step < max - 1e-9 {
        speeds.push(144.0 + i as f64 * step);
        i += 1;
    }
    speeds.push(max.max(144.0));
    speeds
}

#[cfg(test)]
mod tests {
    use super::*;

    const E: Edition = Edition::En1991_2_2003;

    #[test]
    fn table_6_6_damping_by_type_and_span() {
        let cases = [
            (BridgeType::SteelComposite, 10.0, 0.5 + 0.125 * 10.0),
            (BridgeType::SteelComposite, 25.0, 0.5),
            (BridgeType::PrestressedConcrete, 10.0, 1.7),
            (BridgeType::PrestressedConcrete, 20.0, 1.0),
            (BridgeType::PrestressedConcrete, 40.0, 1.0),
            (BridgeType::ReinforcedConcrete, 5.0, 1.5 + 0.07 * 15.0),
            (BridgeType::ReinforcedConcrete, 30.0, 1.5),
        ];
        for (bridge, span, percent) in cases {
            let z = damping_lower_bound(E, bridge, span);
            assert!(
                (z.value - percent / 100.0).abs() < 1e-12,
                "{bridge:?} {span}"
            );
            assert!(z.confirmed);
        }
    }

    #[test]
    fn additional_damping_is_the_listed_values_and_zero_from_30_m() {
        // docs/DESIGN-CHECKS.md: 10 m 0.33 %, 15 m 0.65 %, 20 m 0.30 %, 25 m 0.06 %
        // (two decimals, so to 0.005 %).
        for (span, percent) in [(10.0, 0.33), (15.0, 0.65), (20.0, 0.30), (25.0, 0.06)] {
            let dz = additional_damping(E, span);
            assert!(
                (dz.value * 100.0 - percent).abs() < 0.005,
                "{span}: {}",
                dz.value * 100.0
            );
            assert!(!dz.confirmed);
        }
        assert_eq!(additional_damping(E, 30.0).value, 0.0);
        assert_eq!(additional_damping(E, 45.0).value, 0.0);
    }

    #[test]
    fn acceleration_band_is_the_greatest_of_three() {
        assert_eq!(acceleration_band(E, 3.0, 27.0).value, 30.0);
        assert_eq!(acceleration_band(E, 25.0, 90.0).value, 90.0);
        assert_eq!(acceleration_band(E, 25.0, 35.0).value, 37.5);
    }

    #[test]
    fn irregularity_allowance_by_hand() {
        // L = 20 m, n0 = 5 Hz, v = 50 m/s (a = 1):
        // 56 e^-4 + 50 (100/80 - 1) e^-1 = 1.02566 + 4.59849 -> 0.0562415.
        let expected = (56.0 * (-4f64).exp() + 12.5 * (-1f64).exp()) / 100.0;
        assert!((expected - 0.056_241_5).abs() < 1e-6);
        let phi = irregularity_allowance(E, 20.0, 5.0, 50.0).value;
        assert!((phi - expected).abs() < 1e-12);
        // a = v/22 below 22 m/s: half the effect at 11 m/s.
        let half = irregularity_allowance(E, 20.0, 5.0, 11.0).value;
        assert!((half - expected / 2.0).abs() < 1e-12);
        // Never negative: L n0 / 80 << 1 with L large makes the bracket negative.
        assert_eq!(irregularity_allowance(E, 30.0, 0.5, 50.0).value, 0.0);
    }

    #[test]
    fn dynamic_factor_and_limits() {
        let phi = dynamic_factor(E, -0.012, -0.010).unwrap();
        assert!((phi.value - 0.2).abs() < 1e-12);
        assert!(dynamic_factor(E, 1.0, 0.0).is_none());
        assert_eq!(deck_acceleration_limit(E, TrackType::Ballasted).value, 3.5);
        assert!(deck_acceleration_limit(E, TrackType::Ballasted).confirmed);
        assert!(!deck_acceleration_limit(E, TrackType::DirectFastening).confirmed);
        assert_eq!(twist_limit(E, 120.0).value, 0.0045);
        assert_eq!(twist_limit(E, 200.0).value, 0.003);
        assert_eq!(twist_limit(E, 300.0).value, 0.0015);
        assert_eq!(comfort(E, 1.1).value, Comfort::Good);
        assert_eq!(comfort(E, 2.5).value, Comfort::Insufficient);
    }

    #[test]
    fn fig_6_10_limits_are_continuous_at_20_m_and_decide_the_analysis() {
        let (lower, upper) = frequency_limits(E, 20.0).unwrap().value;
        assert!((lower - 4.0).abs() < 1e-12);
        assert!((23.58 * 20f64.powf(-0.592) - 4.0).abs() < 0.01);
        assert!((upper - 94.76 * 20f64.powf(-0.748)).abs() < 1e-12);
        assert!(frequency_limits(E, 3.0).is_none());
        use DynamicAnalysis::*;
        assert_eq!(dynamic_analysis(E, 250.0, 20.0, 6.0).value, RequiredBySpeed);
        assert_eq!(dynamic_analysis(E, 160.0, 20.0, 6.0).value, NotRequired);
        assert_eq!(
            dynamic_analysis(E, 160.0, 20.0, 3.0).value,
            RequiredByFrequency
        );
        assert_eq!(
            dynamic_analysis(E, 160.0, 120.0, 1.0).value,
            RequiredOutsideFigure
        );
    }

    #[test]
    fn default_speeds_run_from_144_to_1_2_line_speed() {
        let s = default_speeds(300.0, 5.0);
        assert_eq!(s.first(), Some(&144.0));
        assert_eq!(s.last(), Some(&360.0));
        assert!(
            s.windows(2)
                .all(|w| w[1] - w[0] <= 5.0 + 1e-12 && w[1] > w[0])
        );
        assert_eq!(s.len(), 45); // 144, 149, ..., 359, then 360
    }
}
