//! The normalised form of a spec (module docs of `spec`): what the solver
//! reads and what the job resource shows as "the spec as run".

use super::{CarSpec, CarsSpec, Spec, TrainSpec};

impl Spec {
    /// Fills in the defaults that depend on other fields and spells out the
    /// cars. Runs on a spec whose fields passed validation; idempotent.
    pub(super) fn normalise(mut self) -> Spec {
        self.bridge.thickness = Some(self.bridge.deck_thickness());
        self.bridge.width_thickness_ratio = None;

        self.analysis.dt = Some(self.dt());
        self.analysis.dx = None;

        match &mut self.train {
            TrainSpec::Sprung(train) => {
                let cars = train.cars.resolve();
                train.cars = CarsSpec::List(
                    cars.into_iter()
                        .map(|(car_type, params)| CarSpec::explicit(car_type, params))
                        .collect(),
                );
            }
            // Stable, so axles at the same offset keep their order.
            TrainSpec::MovingForces(train) => {
                train.axles.sort_by(|a, b| a.offset.total_cmp(&b.offset));
            }
        }
        self
    }
}
