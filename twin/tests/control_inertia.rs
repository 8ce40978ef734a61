//! The supplementary-inertia controller (MODEL.md §6) in both models: it identifies the
//! wave, tracks the desired mass it steps to, the audit closes with it on, and the two
//! models agree on the gain it brings.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common_paths;

use common_paths::scenario;
use twin::control::InertiaController;
use twin::model::{ModelKind, NoHooks};
use twin::run::{self, NoObserver, RunOutput};

fn run_ch4(kind: ModelKind, set: &[&str]) -> RunOutput {
    let scn = scenario("thesis/ch4-regular-case2.toml", set);
    run::run(kind, &scn, &mut NoObserver).unwrap()
}

/// After the identifier has two periods the desired mass steps from the empty chamber's
/// 112 kg to the mass that tunes the buoy to the wave; the loop follows the step and
/// locks within its band, and the identified frequency is the wave's.
#[test]
fn mass_loop_tracks_the_step_to_the_tuned_mass() {
    let setup = run::setup(&scenario("thesis/ch4-regular-case2.toml", &[])).unwrap();
    let tuned = InertiaController::new(&setup).unwrap().tuned_mass_kg(2.618);
    let out = run_ch4(ModelKind::Lumped, &[]);
    let first = &out.samples[0];
    assert!((first.supplementary_mass_kg - 112.0).abs() < 1e-6);
    let late: Vec<_> = out.samples.iter().filter(|s| s.time_s >= 40.0).collect();
    for s in &late {
        assert!(
            (s.identified_frequency_rad_s - 2.618).abs() < 0.01 * 2.618,
            "identified {} rad/s at {} s",
            s.identified_frequency_rad_s,
            s.time_s
        );
        assert!(
            (s.desired_mass_kg - tuned).abs() < 0.01 * tuned,
            "{}",
            s.desired_mass_kg
        );
        // Within the lock band, or catching up with the latest re-choice of the target.
        assert!(
            (s.supplementary_mass_kg - s.desired_mass_kg).abs() < 0.01 * s.desired_mass_kg,
            "mass {} kg vs desired {} kg at {} s",
            s.supplementary_mass_kg,
            s.desired_mass_kg,
            s.time_s
        );
    }
    // The step was taken: by 30 s the loop has moved most of the way.
    let at30 = out.samples.iter().find(|s| s.time_s >= 30.0).unwrap();
    assert!(at30.supplementary_mass_kg > 112.0 + 0.9 * (tuned - 112.0));
}

/// With control on the audit closes in both models, the controller draws pump work, the
/// summary's net energy is the generated minus the drawn, and control raises the energy.
#[test]
fn control_closes_the_audit_and_raises_the_energy_in_both_models() {
    let mut gains = Vec::new();
    for kind in ModelKind::ALL {
        let on = run_ch4(kind, &[]);
        let off = run_ch4(kind, &["control.inertia.enabled=false"]);
        let s = &on.summary;
        assert!(
            s.energy_audit.residual_fraction < 5e-3,
            "{kind}: {:?}",
            s.energy_audit
        );
        assert!(
            on.samples.last().unwrap().control_energy_j > 0.0,
            "{kind}: no pump work"
        );
        assert_eq!(
            s.net_generated_energy_j,
            s.generated_energy_j - s.control_energy_j
        );
        assert_eq!(off.summary.control_energy_j, 0.0);
        let gain = s.net_generated_energy_j / off.summary.generated_energy_j - 1.0;
        assert!(gain > 0.05, "{kind}: gain {gain}");
        gains.push(gain);
    }
    // The two models agree on the controlled gain E_on/E_off within 3 % (they give
    // +10.7 % and +10.3 %).
    assert!(
        ((1.0 + gains[0]) / (1.0 + gains[1]) - 1.0).abs() < 0.03,
        "gains {gains:?}"
    );
}

/// Disabled, the controller is absent: the run is the passive rig's, bit for bit.
#[test]
fn disabled_control_is_the_passive_rig() {
    let scn = scenario(
        "thesis/ch4-regular-case2.toml",
        &["control.inertia.enabled=false"],
    );
    let setup = run::setup(&scn).unwrap();
    let a = run::run(ModelKind::Lumped, &scn, &mut NoObserver).unwrap();
    let b = run::run_setup(ModelKind::Lumped, &setup, &mut NoHooks, &mut NoObserver).unwrap();
    assert_eq!(a.summary.generated_energy_j, b.summary.generated_energy_j);
    assert_eq!(a.samples.len(), b.samples.len());
}
