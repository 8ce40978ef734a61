//! What the driver watches for while a run goes on, besides the models' own checks
//! (a state not finite, the buoy off the shaft, a gear mesh's teeth through each other):
//! the buoy past an end-stop by more than a bumper can plausibly compress (the end-stops
//! did not hold), and an energy residual running away from the energy put in. Either
//! stops the run with [`ModelError::Unstable`], naming the cause and a step that works.

use crate::energy::Ledger;
use crate::model::{Model, ModelError};
use crate::pto::EndStops;
use crate::setup::Setup;

/// Overrun past an end-stop, as a fraction of the stroke, beyond which the end-stops
/// did not hold: a bumper of the default 1e6 N/m compressed by half the 0.25 m stroke
/// would push with 125 kN, 160 times the buoy's weight.
pub const STROKE_OVERRUN_FRACTION: f64 = 0.5;

/// Audit residual, as a fraction of the energy put in so far (excitation, control work
/// and the stored energy at t = 0, as [`crate::energy::EnergyAudit`] closes it), beyond
/// which the residual is running away: ten times the fraction that fails a finished
/// run ([`crate::energy::AUDIT_FAIL_FRACTION`]).
pub const RUNAWAY_RESIDUAL_FRACTION: f64 = 0.5;

/// Simulated time between two residual checks (a ledger costs about a step).
pub const RESIDUAL_CHECK_INTERVAL_S: f64 = 0.5;

/// The residual below which no check fires, as a fraction of the buoy's weight times its
/// stroke: the start of a run, when little energy has been put in yet.
pub const RESIDUAL_FLOOR_FRACTION: f64 = 0.01;

/// The watch over one run.
#[derive(Debug, Clone)]
pub struct Watch {
    stops: EndStops,
    mass_kg: f64,
    every: u64,
    floor_j: f64,
}

impl Watch {
    /// The watch over a run of `setup` at the step `dt_s`.
    pub fn new(setup: &Setup, dt_s: f64) -> Self {
        let buoy = &setup.scenario.buoy;
        let stops = EndStops::of_buoy(buoy);
        let weight_n = buoy.mass_kg * setup.scenario.water.gravity_m_s2;
        Self {
            stops,
            mass_kg: buoy.mass_kg,
            every: ((RESIDUAL_CHECK_INTERVAL_S / dt_s).round() as u64).max(1),
            floor_j: RESIDUAL_FLOOR_FRACTION * weight_n * stops.stroke_m,
        }
    }

    /// Checks the model after its `steps`-th step; `initial` is the ledger at t = 0.
    pub fn after_step(
        &self,
        steps: u64,
        model: &mut dyn Model,
        initial: &Ledger,
    ) -> Result<(), ModelError> {
        let dt_s = model.dt_s();
        let position_m = model.shaft_position_m();
        let (side, past_m) = self.stops.penetration_m(position_m);
        if past_m > STROKE_OVERRUN_FRACTION * self.stops.stroke_m {
            let k = self.stops.stiffness_n_m;
            // Half the bumper's period on the buoy alone: the step the end-stop needs.
            let limit_s = 0.5 / (k / self.mass_kg).sqrt();
            let cause = if dt_s > limit_s {
                format!(
                    "the step is above half the bumpers' period on the buoy, \
                     0.5/√(k/m) = {limit_s:.3e} s"
                )
            } else {
                format!(
                    "the step is within half the bumpers' period (0.5/√(k/m) = \
                     {limit_s:.3e} s): the bumpers are too soft for this sea, or the \
                     forces on the buoy blew up"
                )
            };
            return Err(ModelError::unstable(
                model.time_s(),
                format!(
                    "stroke overrun: the buoy is {past_m:.3} m past the {} end-stop (stroke \
                     ±{} m), more than {:.0} % of the stroke, which bumpers of \
                     buoy.end_stop_stiffness_n_m = {k} N/m should not let it go: the \
                     end-stops did not hold; {cause}",
                    if side > 0 { "upper" } else { "lower" },
                    self.stops.stroke_m,
                    STROKE_OVERRUN_FRACTION * 100.0
                ),
                dt_s,
                limit_s,
            ));
        }
        if steps.is_multiple_of(self.every) {
            let audit = model.ledger().audit(initial);
            if audit.residual_fraction > RUNAWAY_RESIDUAL_FRACTION
                && audit.residual_j.abs() > self.floor_j
            {
                return Err(ModelError::unstable(
                    model.time_s(),
                    format!(
                        "runaway energy residual: the energy audit's residual is {:.3e} J, \
                         {:.0} % of the energy put in so far (limit {:.0} %): the integration \
                         is creating or destroying energy",
                        audit.residual_j,
                        audit.residual_fraction * 100.0,
                        RUNAWAY_RESIDUAL_FRACTION * 100.0
                    ),
                    dt_s,
                    f64::INFINITY,
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::model::ModelKind;
    use crate::scenario::Scenario;

    fn lumped() -> (Setup, Box<dyn Model>) {
        let scn = Scenario::load(
            &crate::builtin::path("scenarios/thesis/ch3-case2.toml"),
            &[
                "simulation.duration_s=2".into(),
                "simulation.window_s=1".into(),
            ],
        )
        .unwrap();
        let setup = crate::run::setup(&scn).unwrap();
        let model = crate::run::build(ModelKind::Lumped, &setup).unwrap();
        (setup, model)
    }

    #[test]
    fn a_closed_audit_passes_and_a_runaway_residual_stops_the_run() {
        let (setup, mut model) = lumped();
        let watch = Watch::new(&setup, model.dt_s());
        let initial = model.ledger();
        for k in 1..=watch.every {
            model.step().unwrap();
            watch.after_step(k, model.as_mut(), &initial).unwrap();
        }
        // The same model against a ledger that books 1 kJ of excitation nobody
        // received: the residual is all of the energy put in.
        let mut wrong = initial;
        wrong.excitation_j -= 1000.0;
        let e = watch
            .after_step(watch.every, model.as_mut(), &wrong)
            .unwrap_err();
        let text = e.to_string();
        assert!(text.contains("runaway energy residual"), "{text}");
        assert!(text.contains("try simulation.dt_s = 0.005"), "{text}");
        // Between two checks the residual is not looked at.
        assert!(watch
            .after_step(watch.every + 1, model.as_mut(), &wrong)
            .is_ok());
    }

    #[test]
    fn the_step_suggested_reads_as_a_value_to_type() {
        assert_eq!(crate::model::step_that_works_s(0.01, f64::INFINITY), 0.002);
        assert_eq!(crate::model::step_that_works_s(0.005, f64::INFINITY), 0.001);
        assert_eq!(
            crate::model::step_that_works_s(0.002, f64::INFINITY),
            0.0005
        );
        assert_eq!(crate::model::step_that_works_s(0.01, 0.0044), 0.002);
        assert_eq!(crate::model::step_that_works_s(0.04, 0.0012), 0.001);
    }
}
