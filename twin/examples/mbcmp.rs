#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Side by side: the lumped and multibody models on one scenario (`cargo run --release -p twin --example mbcmp -- SCENARIO [key=value]...`).

use twin::multibody::{run_multibody_setup, CouplingParams};
use twin::run::{self, NoObserver};
use twin::scenario::Scenario;
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scn = Scenario::load(std::path::Path::new(&args[0]), &args[1..]).unwrap();
    let setup = run::setup(&scn).unwrap();
    let l = run::run_lumped_setup(&setup, &mut NoObserver)
        .unwrap()
        .summary;
    let dt: f64 = std::env::var("DT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2e-3);
    let it: usize = std::env::var("IT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let t0 = std::time::Instant::now();
    let m = run_multibody_setup(
        &setup,
        CouplingParams {
            dt_s: dt,
            solver_iterations: it,
            ..Default::default()
        },
        &mut NoObserver,
    )
    .unwrap()
    .summary;
    let wall = t0.elapsed().as_secs_f64();
    println!("E lumped {:.2} mb {:.2} ({:+.2}%) | amp {:.4} {:.4} ({:+.2}%) | fly {:.2} {:.2} | resid {:?} | rtf {:.0} | {:?}",
        l.generated_energy_j, m.generated_energy_j, 100.0*(m.generated_energy_j/l.generated_energy_j-1.0),
        l.buoy_amplitude_m, m.buoy_amplitude_m, 100.0*(m.buoy_amplitude_m/l.buoy_amplitude_m-1.0),
        l.flywheel_mean_speed_rad_s, m.flywheel_mean_speed_rad_s, m.energy_audit, scn.simulation.duration_s / wall, m.multibody);
}
