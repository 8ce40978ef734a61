//! Whether any admissible parameter set gives the tank's tilt directions (MODEL.md §5,
//! test 4: case 2's energy fell at every step of 0/5/10/15°, case 3's rose): the lumped
//! model over a grid of the calibration's bounds (C_d, mesh efficiency, guide friction,
//! clutch drag; M1, R_u = 0.1, the scenario files' flywheel), each point's eight runs.
//!
//!     cargo run --release -p twin --example tilt_reach
//!
//! Prints how many points reproduce each direction and both, and the points closest to
//! both (the worst step's change, in % of the energy, on the wrong side).

use std::path::Path;

use twin::model::{ModelKind, NoHooks};
use twin::run::{self, NoObserver, Setup};
use twin::scenario::Scenario;

const TILTS_DEG: [f64; 4] = [0.0, 5.0, 10.0, 15.0];

fn setups(case: &str) -> Result<Vec<Setup>, Box<dyn std::error::Error>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/scenarios/thesis")
        .join(case);
    TILTS_DEG
        .iter()
        .map(|t| {
            let scn = Scenario::load(&path, &[format!("frame.tilt_deg={t}")])?;
            Ok(run::setup(&scn)?)
        })
        .collect()
}

/// Mean generated power at each tilt with the parameters `p` = (C_d, η, μ_g, T_sd).
fn powers(s: &[Setup], p: [f64; 4]) -> Result<Vec<f64>, Box<dyn std::error::Error>> {
    s.iter()
        .map(|setup| {
            let mut s = setup.clone();
            s.hydro.set_drag_coefficient(p[0]);
            s.scenario.buoy.drag_coefficient = p[0];
            let l = &mut s.scenario.pto.losses;
            (l.rack_mesh_efficiency, l.gear_mesh_efficiency) = (p[1], p[1]);
            l.guide_friction_coefficient = p[2];
            l.clutch_drag_torque_n_m = p[3];
            let out = run::run_setup(ModelKind::Lumped, &s, &mut NoHooks, &mut NoObserver)?;
            Ok(out.summary.mean_generated_power_w)
        })
        .collect()
}

/// The worst step against the direction (`rises`), % of the first tilt's power; ≤ 0
/// when every step goes the tank's way.
fn worst_step_pct(p: &[f64], rises: bool) -> f64 {
    p.windows(2)
        .map(|w| 100.0 * (w[1] - w[0]) / p[0] * if rises { -1.0 } else { 1.0 })
        .fold(f64::NEG_INFINITY, f64::max)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (case2, case3) = (setups("ch3-case2.toml")?, setups("ch3-case3.toml")?);
    let mut rows = Vec::new();
    for c_d in [0.2, 0.8, 1.5, 3.0] {
        for eta in [0.90, 0.918, 0.95, 0.99] {
            for k in 0..=30 {
                let mu = 0.01 * f64::from(k);
                for t_sd in [0.0, 0.025, 0.05] {
                    let p = [c_d, eta, mu, t_sd];
                    let w2 = worst_step_pct(&powers(&case2, p)?, false);
                    let w3 = worst_step_pct(&powers(&case3, p)?, true);
                    rows.push((p, w2, w3));
                }
            }
        }
    }
    let n = rows.len();
    let falls = rows.iter().filter(|r| r.1 < 0.0).count();
    let rises = rows.iter().filter(|r| r.2 < 0.0).count();
    let both = rows.iter().filter(|r| r.1 < 0.0 && r.2 < 0.0).count();
    println!("{n} admissible points (C_d × η × μ_g × T_sd = 4 × 4 × 31 × 3)");
    println!(
        "case 2 falls at every step: {falls}; case 3 rises at every step: {rises}; both: {both}"
    );
    rows.sort_by(|a, b| a.1.max(a.2).total_cmp(&b.1.max(b.2)));
    println!("closest to both (worst step on the wrong side, % of the 0° power):");
    println!("  C_d    η      μ_g   T_sd (N·m)  case 2  case 3");
    for (p, w2, w3) in rows.iter().take(8) {
        println!(
            "  {:<5}  {:<5}  {:.2}  {:<10}  {:+.3}  {:+.3}",
            p[0], p[1], p[2], p[3], w2, w3
        );
    }
    Ok(())
}
