//! Quantities derived from a spec: speed, train, time grid, job size.
//!
//! They read a normalised spec, but also give the values normalisation would
//! give on a spec built in code (`dt` absent: `dx / v`; `thickness` absent:
//! `width / width_thickness_ratio` or the default), so `Spec::paper(..)` works
//! as it is. On an invalid spec they may return non-finite numbers.

use crate::model::train::{CarParameters, MovingAxle, Train};

use super::defaults::{DEFAULT_DX, DEFAULT_THICKNESS};
use super::{
    BridgeModelKind, BridgeSpec, CarSpec, CarType, CarsSpec, Spec, SprungTrainSpec, TimeGrid,
    TrainSpec,
};

/// Slack in the step counts (MODEL.md, Time integration) so that a distance
/// that is a whole number of steps up to rounding (426.875 m / 0.05 m) does
/// not get an extra step.
const STEP_ROUNDING: f64 = 1e-9;

/// How big a job is, for the limits in `validate.rs` and for scheduling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JobSize {
    /// Time steps after the initial state (as [`TimeGrid::steps`]).
    pub steps: usize,
    /// Bridge DOFs before boundary conditions: plate `3 nodes_x nodes_y
    /// spans`, beam `2 (elements_per_span + 1) spans`.
    pub bridge_dofs: usize,
    /// Plate nodes per span (`nodes_x nodes_y`); 0 for a beam.
    pub plate_nodes_per_span: usize,
    /// `bridge_dofs * steps`: the solver's work scales with it.
    pub work: f64,
    /// Numbers kept in the result series: `(2 probes + cars + 2 axles) steps
    /// / every` (displacement and acceleration per probe, one carbody
    /// acceleration per car, one contact force per wheel).
    pub stored_values: f64,
}

impl CarSpec {
    /// The preset of `type` (trailer when absent) with the given overrides.
    pub fn parameters(&self) -> CarParameters {
        let p = match self.car_type.unwrap_or(CarType::Trailer) {
            CarType::Motor => CarParameters::MOTOR,
            CarType::Trailer => CarParameters::TRAILER,
        };
        CarParameters {
            m_c: self.m_c.unwrap_or(p.m_c),
            j_c: self.j_c.unwrap_or(p.j_c),
            m_t: self.m_t.unwrap_or(p.m_t),
            j_t: self.j_t.unwrap_or(p.j_t),
            m_w: self.m_w.unwrap_or(p.m_w),
            k_s: self.k_s.unwrap_or(p.k_s),
            c_s: self.c_s.unwrap_or(p.c_s),
            k_p: self.k_p.unwrap_or(p.k_p),
            c_p: self.c_p.unwrap_or(p.c_p),
            l_c: self.l_c.unwrap_or(p.l_c),
            l_t: self.l_t.unwrap_or(p.l_t),
        }
    }

    /// A car with its type and every parameter spelt out (the normalised form).
    pub fn explicit(car_type: CarType, p: CarParameters) -> Self {
        Self {
            car_type: Some(car_type),
            m_c: Some(p.m_c),
            j_c: Some(p.j_c),
            m_t: Some(p.m_t),
            j_t: Some(p.j_t),
            m_w: Some(p.m_w),
            k_s: Some(p.k_s),
            c_s: Some(p.c_s),
            k_p: Some(p.k_p),
            c_p: Some(p.c_p),
            l_c: Some(p.l_c),
            l_t: Some(p.l_t),
        }
    }
}

impl CarsSpec {
    /// The cars, front first, each with its type and parameters: a count `N`
    /// is the paper formation (motor, `N - 2` trailers, motor; `N = 1` one
    /// motor car), MODEL.md, Train.
    pub fn resolve(&self) -> Vec<(CarType, CarParameters)> {
        match self {
            CarsSpec::Count(n) => (0..*n)
                .map(|i| {
                    if i == 0 || i + 1 == *n {
                        (CarType::Motor, CarParameters::MOTOR)
                    } else {
                        (CarType::Trailer, CarParameters::TRAILER)
                    }
                })
                .collect(),
            CarsSpec::List(cars) => cars
                .iter()
                .map(|car| (car.car_type.unwrap_or(CarType::Trailer), car.parameters()))
                .collect(),
        }
    }
}

impl SprungTrainSpec {
    /// Parameters of every car, front first.
    pub fn car_parameters(&self) -> Vec<CarParameters> {
        self.cars.resolve().into_iter().map(|(_, p)| p).collect()
    }
}

impl TrainSpec {
    /// km/h, as given.
    pub fn speed_kmh(&self) -> f64 {
        match self {
            TrainSpec::Sprung(t) => t.speed_kmh,
            TrainSpec::MovingForces(t) => t.speed_kmh,
        }
    }
}

impl BridgeSpec {
    /// Deck thickness `h`, m: `thickness`, else `width / width_thickness_ratio`
    /// (MODEL.md, Plate model), else the paper's 2.6 m.
    pub fn deck_thickness(&self) -> f64 {
        match (self.thickness, self.width_thickness_ratio) {
            (Some(h), _) => h,
            (None, Some(ratio)) => self.width / ratio,
            (None, None) => DEFAULT_THICKNESS,
        }
    }
}

impl Spec {
    /// Train speed `v`, m/s (`speed_kmh / 3.6`; MODEL.md, Units).
    pub fn speed(&self) -> f64 {
        self.train.speed_kmh() / 3.6
    }

    /// Total length of the bridge, `spans * span_length`, m.
    pub fn bridge_length(&self) -> f64 {
        self.bridge.spans as f64 * self.bridge.span_length
    }

    /// The train model: sprung cars (`Train::sprung`) or moving axle forces,
    /// axles sorted by offset.
    pub fn train(&self) -> Train {
        match &self.train {
            TrainSpec::Sprung(t) => Train::sprung(&t.car_parameters(), t.car_length),
            TrainSpec::MovingForces(t) => {
                let mut axles: Vec<MovingAxle> = t
                    .axles
                    .iter()
                    .map(|a| MovingAxle {
                        offset: a.offset,
                        force: a.force,
                    })
                    .collect();
                axles.sort_by(|a, b| a.offset.total_cmp(&b.offset));
                Train::MovingForces { axles }
            }
        }
    }

    /// Time step, s: `analysis.dt`, else `dx / v` (MODEL.md, Time integration).
    pub fn dt(&self) -> f64 {
        self.analysis
            .dt
            .unwrap_or_else(|| self.analysis.dx.unwrap_or(DEFAULT_DX) / self.speed())
    }

    /// The time grid (MODEL.md, Time integration): the first axle starts
    /// `lead_in` before the bridge and the train runs at constant speed until
    /// its last axle is `lead_out` past the end, i.e. over `lead_in +
    /// bridge_length + lead_out + axle_span`, then `tail` seconds more (the
    /// train keeps running). `steps = ceil(distance / (v dt)) + ceil(tail /
    /// dt)`, each up to a rounding slack of 1e-9 steps: 8,538 steps of 6e-4 s
    /// for the paper's case.
    pub fn time_grid(&self) -> TimeGrid {
        let (dt, speed) = (self.dt(), self.speed());
        TimeGrid {
            dt,
            steps: steps(self.run_distance(), speed, dt, self.analysis.tail),
            start_position: -self.analysis.lead_in,
            speed,
        }
    }

    /// The x-range every wheel visits during the run, m: from the last axle
    /// at the start, `-lead_in - axle_span`, to the first axle at the end,
    /// `bridge_length + lead_out + axle_span + v tail`. Irregularity profiles
    /// must cover it.
    pub fn contact_range(&self) -> (f64, f64) {
        let axle_span = self.train().axle_span();
        let a = &self.analysis;
        (
            -a.lead_in - axle_span,
            self.bridge_length() + a.lead_out + axle_span + self.speed() * a.tail,
        )
    }

    /// Number of probes when `outputs.probes` is `None`: one per plate node
    /// line across the mid-span (`nodes_y`) or one per beam, in every span.
    pub fn default_probe_count(&self) -> usize {
        let per_span = match self.bridge.model {
            BridgeModelKind::Plate => self.bridge.plate.nodes_y,
            BridgeModelKind::Beam => 1,
        };
        per_span * self.bridge.spans
    }

    /// The size of the job (the quantities `validate.rs` limits).
    pub fn estimated_size(&self) -> JobSize {
        let b = &self.bridge;
        let plate_nodes_per_span = match b.model {
            BridgeModelKind::Plate => b.plate.nodes_x.saturating_mul(b.plate.nodes_y),
            BridgeModelKind::Beam => 0,
        };
        let bridge_dofs = match b.model {
            BridgeModelKind::Plate => 3usize.saturating_mul(plate_nodes_per_span),
            BridgeModelKind::Beam => {
                2usize.saturating_mul(b.beam.elements_per_span.saturating_add(1))
            }
        }
        .saturating_mul(b.spans);
        let steps = self.time_grid().steps;
        let probes = self
            .outputs
            .probes
            .as_ref()
            .map_or_else(|| self.default_probe_count(), Vec::len);
        let train = self.train();
        let series = 2 * probes + train.car_count() + 2 * train.axle_offsets().len();
        JobSize {
            steps,
            bridge_dofs,
            plate_nodes_per_span,
            work: bridge_dofs as f64 * steps as f64,
            stored_values: series as f64 * steps as f64 / self.outputs.every as f64,
        }
    }

    /// Distance the first axle travels before the tail, m.
    fn run_distance(&self) -> f64 {
        let a = &self.analysis;
        a.lead_in + self.bridge_length() + a.lead_out + self.train().axle_span()
    }
}

/// Steps to travel `distance` at `speed` in steps of `dt`, plus the tail;
/// saturates (a float-to-int `as` does) on absurd inputs, which validation
/// refuses.
fn steps(distance: f64, speed: f64, dt: f64, tail: f64) -> usize {
    let run = (distance / (speed * dt) - STEP_ROUNDING).ceil();
    let tail = (tail / dt - STEP_ROUNDING).ceil();
    (run.max(0.0) as usize).saturating_add(tail.max(0.0) as usize)
}
