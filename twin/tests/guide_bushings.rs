//! The shaft guide's two bushings (urdf/wec.urdf's `guide_bushing_lower` and
//! `guide_bushing_upper`) against closed forms, in both models.
//!
//! Static tilted shaft: in still water at rest, buoyancy balances the weight, so the
//! across-shaft loads are a couple: buoyancy ρgV·sin β through the sphere centre and the
//! weight M·g·sin β at the centre of mass, c below it. The bushings, u₁ and u₂ along the
//! shaft, take that couple and nothing else: N₁ = −N₂ = c·M·g·sin β/(u₂ − u₁), and the
//! friction that holds the shaft is μ_g·(|N₁| + |N₂|).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common_paths;

use common_paths::scenario;
use twin::mechanism::{default_urdf, Mechanism};
use twin::model::{ModelKind, NoHooks};
use twin::pto::{AcrossLoads, Guide};
use twin::run::{self, NoObserver, RunOutput};

fn run(kind: ModelKind, set: &[&str]) -> RunOutput {
    let scn = scenario("thesis/ch3-case2.toml", set);
    let setup = run::setup(&scn).unwrap();
    run::run_setup(kind, &setup, &mut NoHooks, &mut NoObserver).unwrap()
}

#[test]
fn the_urdf_places_the_bushings_on_the_frame_around_the_pinions() {
    let g = Mechanism::load(&default_urdf())
        .unwrap()
        .guide_geometry()
        .unwrap();
    let [u1, u2] = g.bushings_m;
    assert!(
        (u1 - 0.7219).abs() < 1e-12 && (u2 - 1.4669).abs() < 1e-12,
        "{g:?}"
    );
    // The pinions mesh between the two bushings; the centre of mass is the buoy link's.
    assert!(u1 < g.pinion_contact_m && g.pinion_contact_m < u2, "{g:?}");
    assert!((g.centre_of_mass_m + 0.225).abs() < 1e-12, "{g:?}");
}

#[test]
fn reactions_balance_force_and_moment_of_a_cantilevered_shaft() {
    let guide = Guide {
        geometry: twin::mechanism::GuideGeometry {
            bushings_m: [0.7, 1.5],
            centre_of_mass_m: -0.2,
            pinion_contact_m: 0.9,
        },
        friction_coefficient: 0.1,
    };
    // 100 N at the sphere centre, 0.05 m up the shaft: below both bushings, so the
    // lower one pushes back with the lever (u₂ − l)/(u₂ − u₁) and the upper one pulls.
    let n = guide.reactions_n(
        0.05,
        &AcrossLoads {
            at_centre_n: 100.0,
            ..Default::default()
        },
    );
    let d = 0.8;
    assert!((n[0] + 100.0 * (1.5 - 0.05) / d).abs() < 1e-9, "{n:?}");
    assert!((n[1] - 100.0 * (0.7 - 0.05) / d).abs() < 1e-9, "{n:?}");
    assert!((guide.friction_n(n) - 0.1 * 100.0 * (1.45 + 0.65) / d).abs() < 1e-9);
    // A force between the bushings splits by the lever rule with no extra load.
    let n = guide.reactions_n(
        0.0,
        &AcrossLoads {
            at_pinions_n: 50.0,
            ..Default::default()
        },
    );
    assert!((n[0] + 50.0 * 0.6 / d).abs() < 1e-9 && (n[1] + 50.0 * 0.2 / d).abs() < 1e-9);
    assert!((guide.friction_n(n) - 0.1 * 50.0).abs() < 1e-9);
}

#[test]
fn a_static_tilted_shaft_loads_both_bushings_with_the_weight_couple_in_both_models() {
    let g = Mechanism::load(&default_urdf())
        .unwrap()
        .guide_geometry()
        .unwrap();
    let d = g.bushings_m[1] - g.bushings_m[0];
    for (tilt_deg, mass_kg) in [(5.0, 78.0), (15.0, 78.0), (10.0, 178.0)] {
        let tilt = format!("frame.tilt_deg={tilt_deg}");
        let mass = format!("buoy.mass_kg={mass_kg}");
        let set = [
            "wave.kind=still",
            "simulation.duration_s=4",
            "simulation.window_s=2",
            "pto.losses.guide_friction_coefficient=0.1",
            tilt.as_str(),
            mass.as_str(),
        ];
        let couple = g.centre_of_mass_m * mass_kg * 9.81 * f64::to_radians(tilt_deg).sin();
        let expected = [couple / d, -couple / d];
        for kind in [ModelKind::Lumped, ModelKind::Multibody] {
            let out = run(kind, &set);
            let last = out.samples.last().unwrap();
            let got = [last.bushing_lower_n, last.bushing_upper_n];
            for k in 0..2 {
                assert!(
                    (got[k] - expected[k]).abs() <= 0.01 * expected[k].abs(),
                    "{kind:?} β = {tilt_deg}°, M = {mass_kg} kg: bushing {k} {} N, closed form {} N",
                    got[k],
                    expected[k]
                );
            }
            // No net force across: the side load is the couple's, zero.
            assert!(
                last.side_load_n.abs() < 1e-6 * expected[0].abs(),
                "{kind:?}"
            );
            assert!(last.buoy_position_m.abs() < 1e-9, "{kind:?} moved");
        }
    }
}

#[test]
fn the_guide_friction_in_the_ledger_is_mu_times_both_reactions_along_the_path() {
    // In waves: the ledger's guide energy against μ_g·∫(|N₁| + |N₂|)·|l̇| dt from the
    // recorded reactions (trapezoids of the output samples), both models.
    for kind in [ModelKind::Lumped, ModelKind::Multibody] {
        let out = run(
            kind,
            &[
                "frame.tilt_deg=15",
                "pto.losses.guide_friction_coefficient=0.2",
                "simulation.duration_s=30",
                "simulation.window_s=10",
                "simulation.dt_s=0.005",
                "simulation.output_interval_s=0.005",
            ],
        );
        let s = &out.summary;
        let w = out
            .samples
            .windows(2)
            .filter(|p| {
                p[0].time_s >= s.window_start_s - 1e-9 && p[1].time_s <= s.window_end_s + 1e-9
            })
            .map(|p| {
                let f = |x: &twin::signals::Sample| {
                    0.2 * (x.bushing_lower_n.abs() + x.bushing_upper_n.abs())
                        * x.buoy_velocity_m_s.abs()
                };
                0.5 * (f(&p[0]) + f(&p[1])) * (p[1].time_s - p[0].time_s)
            })
            .sum::<f64>();
        let ledger = s.window_energy.guide_friction_j;
        assert!(ledger > 10.0, "{kind:?}: {ledger} J");
        assert!(
            (w - ledger).abs() <= 0.03 * ledger,
            "{kind:?}: ledger {ledger} J, from the reactions {w} J"
        );
    }
}

#[test]
fn a_larger_guide_friction_lowers_the_tilt_gain_within_the_couples_bound() {
    // The tilt adds the weight's couple |M_c| = |c|·M·g·sin β to the bushings, ±|M_c|/d
    // each: with μ_g the guide's extra loss at 15° over 0° is at most μ_g·2|M_c|/d times
    // the shaft's path ∫|l̇| dt, and it lowers the energy gained by tilting as μ_g grows.
    let g = Mechanism::load(&default_urdf())
        .unwrap()
        .guide_geometry()
        .unwrap();
    let d = g.bushings_m[1] - g.bushings_m[0];
    let couple = g.centre_of_mass_m.abs() * 78.0 * 9.81 * 15f64.to_radians().sin();
    let mut gains = Vec::new();
    for mu in [0.0, 0.1, 0.3] {
        let mu_set = format!("pto.losses.guide_friction_coefficient={mu}");
        let at = |tilt: &str| run(ModelKind::Lumped, &[tilt, mu_set.as_str()]);
        let (flat, tilted) = (at("frame.tilt_deg=0"), at("frame.tilt_deg=15"));
        let (e0, e1) = (&flat.summary, &tilted.summary);
        gains.push(e1.mean_generated_power_w / e0.mean_generated_power_w - 1.0);
        let path_m = tilted
            .samples
            .windows(2)
            .filter(|p| p[0].time_s >= e1.window_start_s - 1e-9)
            .map(|p| {
                0.5 * (p[0].buoy_velocity_m_s.abs() + p[1].buoy_velocity_m_s.abs())
                    * (p[1].time_s - p[0].time_s)
            })
            .sum::<f64>();
        let extra = e1.window_energy.guide_friction_j - e0.window_energy.guide_friction_j;
        let bound = mu * 2.0 * couple / d * path_m;
        assert!(
            extra >= 0.0 && extra <= bound,
            "μ_g = {mu}: {extra} J, bound {bound} J"
        );
    }
    assert!(gains[0] > gains[1] && gains[1] > gains[2], "{gains:?}");
}

#[test]
fn both_models_load_the_bushings_alike_in_waves() {
    // Two implementations of the same reactions (lumped: the loads at their points of
    // action; multibody: the prismatic joint's force and torque): the guide's energy and
    // the mean of |N₁| + |N₂| over the window agree at 0 and 15°.
    for tilt in ["frame.tilt_deg=0", "frame.tilt_deg=15"] {
        let set = [tilt, "pto.losses.guide_friction_coefficient=0.11"];
        let [l, m] = [ModelKind::Lumped, ModelKind::Multibody].map(|k| run(k, &set));
        let mean_n = |o: &RunOutput| {
            let w: Vec<_> = o
                .samples
                .iter()
                .filter(|s| s.time_s >= o.summary.window_start_s)
                .collect();
            w.iter()
                .map(|s| s.bushing_lower_n.abs() + s.bushing_upper_n.abs())
                .sum::<f64>()
                / w.len() as f64
        };
        let (gl, gm) = (
            l.summary.window_energy.guide_friction_j,
            m.summary.window_energy.guide_friction_j,
        );
        assert!(
            (gl - gm).abs() < 0.02 * gl,
            "{tilt}: guide energy {gl} J lumped, {gm} J multibody"
        );
        let (nl, nm) = (mean_n(&l), mean_n(&m));
        assert!(
            (nl - nm).abs() < 0.02 * nl,
            "{tilt}: mean |N1|+|N2| {nl} N lumped, {nm} N multibody"
        );
    }
}

#[test]
fn the_tilt_actuator_brings_the_frame_to_its_angle_and_the_bushings_to_its_couple() {
    // Multibody: the frame's linear actuator (a position servo) ramps the tilt from 0 to
    // 10° over 1–3 s in still water; at the end the frame is at 10° and the bushings
    // carry the static couple of 10°.
    let g = Mechanism::load(&default_urdf())
        .unwrap()
        .guide_geometry()
        .unwrap();
    let d = g.bushings_m[1] - g.bushings_m[0];
    let out = run(
        ModelKind::Multibody,
        &[
            "wave.kind=still",
            "simulation.duration_s=8",
            "simulation.window_s=2",
            "pto.losses.guide_friction_coefficient=0.1",
            "frame.tilt_deg=0",
            "frame.tilt_final_deg=10",
            "frame.tilt_ramp_start_s=1",
            "frame.tilt_ramp_end_s=3",
        ],
    );
    let last = out.samples.last().unwrap();
    let beta = 10f64.to_radians();
    assert!(
        (last.frame_tilt_rad - beta).abs() < 1e-3,
        "{}",
        last.frame_tilt_rad
    );
    let couple = g.centre_of_mass_m * 78.0 * 9.81 * last.frame_tilt_rad.sin();
    for (got, want) in [
        (last.bushing_lower_n, couple / d),
        (last.bushing_upper_n, -couple / d),
    ] {
        assert!(
            (got - want).abs() <= 0.02 * want.abs(),
            "{got} N against {want} N"
        );
    }
}
