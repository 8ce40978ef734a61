//! The multibody twin against the lumped model and against conservation: agreement on
//! the thesis cases with an ideal mechanism, a lossless mechanism that keeps its energy,
//! backlash that costs energy but never creates it, tilt, determinism, bad mechanism
//! descriptions.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::approx_constant)]

mod common_paths;

use std::path::PathBuf;

use common_paths::scenario;
use twin::hydro::force::{BuoyHydro, HydroConfig, RadiationChoice};
use twin::mechanism::{default_urdf, Mechanism};
use twin::multibody::{CouplingParams, MultibodyModel, TiltProfile};
use twin::pto::{BrakeLaw, Brmc, MechanismLosses, ShaftFriction};
use twin::run::{self, NoObserver};
use twin::scenario::Scenario;
use twin::waves::WaveField;

/// Runs a prepared setup through a model with the one driver, no hooks.
fn run_model(kind: twin::ModelKind, setup: &run::Setup) -> Result<run::RunOutput, run::RunError> {
    run::run_setup(kind, setup, &mut twin::model::NoHooks, &mut NoObserver)
}

fn both(scn: &Scenario) -> (twin::energy::Summary, twin::energy::Summary) {
    let setup = run::setup(scn).unwrap();
    let l = run_model(twin::ModelKind::Lumped, &setup).unwrap().summary;
    let m = run_model(twin::ModelKind::Multibody, &setup)
        .unwrap()
        .summary;
    (l, m)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// With zero backlash and no tilt the multibody twin reproduces the lumped model.
#[test]
fn ideal_mechanism_matches_the_lumped_model_on_chapter_3_cases() {
    for case in ["ch3-case1", "ch3-case2", "ch3-case3"] {
        let (l, m) = both(&scenario(&format!("thesis/{case}.toml"), &[]));
        let de = rel(m.generated_energy_j, l.generated_energy_j);
        let da = rel(m.buoy_amplitude_m, l.buoy_amplitude_m);
        assert!(
            de < 0.02,
            "{case}: energy {} vs {} J",
            m.generated_energy_j,
            l.generated_energy_j
        );
        assert!(
            da < 0.02,
            "{case}: amplitude {} vs {} m",
            m.buoy_amplitude_m,
            l.buoy_amplitude_m
        );
        assert!(
            m.energy_audit.residual_fraction < 0.005,
            "{case}: {:?}",
            m.energy_audit
        );
        assert_eq!(m.multibody.unwrap().mesh_impacts, 0);
    }
}

/// A larger gap never creates energy; every gap > 0 shows impacts.
#[test]
fn backlash_costs_energy_and_never_creates_it() {
    let mut last = f64::INFINITY;
    for b in [0.0, 0.00025, 0.0005, 0.001, 0.002] {
        let scn = scenario("thesis/ch3-case2.toml", &[&format!("pto.backlash_m={b}")]);
        let (_, m) = both(&scn);
        let f = m.multibody.unwrap();
        assert!(
            m.generated_energy_j <= last * (1.0 + 1e-4),
            "gap {b}: {} J after {last} J",
            m.generated_energy_j
        );
        assert!(
            m.energy_audit.residual_fraction < 0.005,
            "gap {b}: {:?}",
            m.energy_audit
        );
        if b > 0.0 {
            assert!(f.mesh_impacts > 0, "gap {b}: no impacts");
        }
        last = m.generated_energy_j;
    }
}

/// No radiation, drag, friction or brake, no wave: released from an offset, the buoy
/// drives the flywheel through the compliant meshes and clutches for 60 s and the total
/// mechanical energy stays within 0.1 %.
#[test]
fn lossless_mechanism_conserves_energy_over_60_s() {
    let scn = scenario("thesis/free-decay.toml", &["pto.enabled=true"]);
    let setup = run::setup(&scn).unwrap();
    let config = HydroConfig {
        radiation: RadiationChoice::None,
        drag_coefficient: 0.0,
        ..*setup.hydro.config()
    };
    let hydro = BuoyHydro::new(&setup.database, &WaveField::still(1.2, 9.81), config).unwrap();
    let brmc = Brmc {
        pinion_radius_m: 0.05,
        gear_ratio: 4.0,
        flywheel_inertia_kg_m2: 0.0175,
        brake: BrakeLaw::NONE,
        friction: ShaftFriction::NONE,
        losses: MechanismLosses::NONE,
    };
    let mut mech = Mechanism::load(&default_urdf()).unwrap();
    mech.adapt(78.0, 0.0175, 0.6, scn.draft_m().unwrap(), false);
    let params = CouplingParams {
        rack_damping_n_s_m: 0.0,
        gear_damping_n_s_m: 0.0,
        sprag_damping_n_m_s_rad: 0.0,
        ..CouplingParams::default()
    };
    let mut m = MultibodyModel::new(
        mech,
        hydro,
        brmc,
        78.0,
        TiltProfile::constant(0.0),
        params,
        None,
    )
    .unwrap();
    m.set_initial(0.08, 0.0);
    let e0 = m.stored_energy_j();
    for _ in 0..(60.0 / params.dt_s) as usize {
        m.step().unwrap();
    }
    let e1 = m.stored_energy_j();
    let (_, u) = m.joint_state();
    assert!(u[5] > 1.0, "the flywheel was not driven");
    assert!(rel(e1, e0) < 1e-3, "energy {e0} J → {e1} J");
}

/// Tilt 0–15° in cases 2 and 3: both models run, close their audits and agree.
#[test]
fn tilt_sweep_agrees_with_the_lumped_model() {
    for case in ["ch3-case2", "ch3-case3"] {
        for tilt in [0.0, 5.0, 10.0, 15.0] {
            let scn = scenario(
                &format!("thesis/{case}.toml"),
                &[
                    &format!("frame.tilt_deg={tilt}"),
                    "simulation.duration_s=40",
                    "simulation.window_s=15",
                ],
            );
            let (l, m) = both(&scn);
            assert!(
                rel(m.generated_energy_j, l.generated_energy_j) < 0.03,
                "{case} {tilt}°: {} vs {}",
                m.generated_energy_j,
                l.generated_energy_j
            );
            assert!(m.energy_audit.residual_fraction < 0.005);
        }
    }
}

/// A ramp of the actuator from 0 to 15° during the run: the frame follows it and the
/// actuator's effort is recorded.
#[test]
fn tilt_ramp_is_followed_and_its_effort_recorded() {
    let scn = scenario(
        "thesis/ch3-case2.toml",
        &[
            "frame.tilt_final_deg=15",
            "frame.tilt_ramp_start_s=10",
            "frame.tilt_ramp_end_s=40",
            "simulation.duration_s=45",
            "simulation.window_s=5",
        ],
    );
    let setup = run::setup(&scn).unwrap();
    let out = run_model(twin::ModelKind::Multibody, &setup).unwrap();
    let last = out.mechanism.last().unwrap();
    assert!(
        (last.tilt_rad - 15f64.to_radians()).abs() < 1e-3,
        "tilt {}",
        last.tilt_rad
    );
    let mid = &out.mechanism[out.mechanism.len() / 2];
    assert!(mid.tilt_rad > 0.01 && mid.tilt_rad < 15f64.to_radians());
    assert!(out
        .mechanism
        .iter()
        .any(|m| m.actuator_torque_n_m.abs() > 1.0));
    // The servo-held frame vibrates with the mesh reactions and its damper takes some
    // energy the actuator-work estimate (motor impulse × frame rate) only approximates.
    assert!(
        out.summary.energy_audit.residual_fraction < 0.05,
        "{:?}",
        out.summary.energy_audit
    );
}

#[test]
fn multibody_runs_are_deterministic() {
    let scn = scenario(
        "thesis/ch3-case2.toml",
        &[
            "simulation.duration_s=10",
            "simulation.window_s=5",
            "pto.backlash_m=0.0005",
        ],
    );
    let setup = run::setup(&scn).unwrap();
    let a = run_model(twin::ModelKind::Multibody, &setup).unwrap();
    let b = run_model(twin::ModelKind::Multibody, &setup).unwrap();
    assert_eq!(a.samples, b.samples);
    assert_eq!(a.mechanism, b.mechanism);
}

fn urdf_error(edit: impl Fn(String) -> String) -> String {
    let text = twin::builtin::read_to_string(&default_urdf()).unwrap();
    Mechanism::from_str(&edit(text), &default_urdf())
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_mechanism_descriptions_name_the_element() {
    let e = urdf_error(|t| {
        t.replace(
            "<joint name=\"output_joint\"",
            "<joint name=\"output_renamed\"",
        )
    });
    assert!(
        e.contains("joint output_joint") && e.contains("missing"),
        "{e}"
    );
    let e = urdf_error(|t| {
        t.replace("<link name=\"flywheel\">", "<link name=\"wheel\">")
            .replace("<child link=\"flywheel\"/>", "<child link=\"wheel\"/>")
    });
    assert!(e.contains("link flywheel"), "{e}");
    let e = urdf_error(|t| {
        t.replace(
            "ixx=\"0.0006\" ixy=\"0\" ixz=\"0\" iyy=\"0.00075\"",
            "ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0.00075\"",
        )
    });
    assert!(
        e.contains("link pinion_up") && e.contains("positive definite"),
        "{e}"
    );
    let e = urdf_error(|t| t.replacen("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 0 0\"/>", 1));
    assert!(e.contains("joint tilt") && e.contains("zero length"), "{e}");
    let e = urdf_error(|_| "<robot".to_string());
    assert!(e.contains("not a readable URDF"), "{e}");
    // Negative backlash is refused by the scenario.
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios/thesis/ch3-case2.toml");
    let e = Scenario::load(&path, &["pto.backlash_m=-0.001".to_string()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("pto.backlash_m"), "{e}");
}

/// The URDF is valid for an independent parser (yourdfpy, from PyPI).
#[test]
fn urdf_passes_an_independent_parser() {
    let code = "import sys, yourdfpy\nr = yourdfpy.URDF.load(sys.argv[1], load_meshes=False, build_scene_graph=False)\nassert r.validate(), 'invalid'\nprint(len(r.robot.links), len(r.robot.joints))";
    let out = std::process::Command::new("python3")
        .args(["-c", code])
        .arg(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../urdf/wec.urdf"))
        .output();
    let Ok(out) = out else {
        eprintln!("SKIPPED: python3 is not installed");
        return;
    };
    let stderr = String::from_utf8_lossy(&out.stderr);
    if stderr.contains("No module named 'yourdfpy'") {
        eprintln!("SKIPPED: yourdfpy is not installed (pip install -r tests/requirements.txt)");
        return;
    }
    assert!(out.status.success(), "{stderr}");
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "12 11");
}

/// The transmission's geometry is the URDF's: a scenario whose gear ratio disagrees with
/// the URDF's pitch radii is bad input that names the key and the URDF.
#[test]
fn gear_ratio_must_match_the_urdf() {
    let scn = scenario("thesis/ch3-case2.toml", &["pto.gear_ratio=5"]);
    let setup = run::setup(&scn).unwrap();
    let err = run_model(twin::ModelKind::Multibody, &setup).unwrap_err();
    assert!(err.is_bad_input(), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("pto.gear_ratio") && msg.contains("wec.urdf"),
        "{msg}"
    );
}

/// On a fixed frame the turning links and the shaft are on locked axes, with no
/// joint for the solver; on the tilt servo (`frame.tilt_servo = true`: the frame is a dynamic body the servo
/// holds at its tilt) they are on Rapier's revolute joints. The two mechanisms turn
/// alike: window energies and amplitude within 2e-5 (measured: 3.6e-6, what the servo's
/// compliance lets the frame move), the same clutch engagements, the window's books
/// closed to 1e-4. Level only: tilted, the frame's weight turns the servo off its
/// target (6.7e-4 of the energy at 10°); the tilted fixed frame is judged against the
/// lumped model by `tilt_sweep_agrees_with_the_lumped_model`.
#[test]
fn links_on_locked_axes_turn_as_on_revolute_joints() {
    {
        let tilt = 0;
        let at = |servo: bool| {
            let set = [
                format!("frame.tilt_deg={tilt}"),
                format!("frame.tilt_servo={servo}"),
                "simulation.duration_s=30".to_string(),
                "simulation.window_s=10".to_string(),
            ];
            let set: Vec<&str> = set.iter().map(String::as_str).collect();
            let setup = run::setup(&scenario("thesis/ch3-case2.toml", &set)).unwrap();
            let mut model = twin::multibody::build(&setup, CouplingParams::default()).unwrap();
            let joints = model.solver_joints();
            let out = run::drive(
                &mut model,
                &setup,
                &mut twin::model::NoHooks,
                &mut NoObserver,
            )
            .unwrap();
            (joints, out.summary)
        };
        let ((locked_joints, locked), (jointed_joints, jointed)) = (at(false), at(true));
        // None on the fixed frame (the shaft on locked axes too); on the servo the
        // tilt joint, the shaft's prismatic joint and five revolute joints.
        assert_eq!((locked_joints, jointed_joints), (0, 7), "tilt {tilt}°");
        // Tilted, the fixed frame's shaft is on locked axes as well.
        let tilted =
            run::setup(&scenario("thesis/ch3-case2.toml", &["frame.tilt_deg=10"])).unwrap();
        let model = twin::multibody::build(&tilted, CouplingParams::default()).unwrap();
        assert_eq!(model.solver_joints(), 0);
        for (name, a, b) in [
            (
                "generated energy",
                locked.generated_energy_j,
                jointed.generated_energy_j,
            ),
            (
                "absorbed power",
                locked.mean_absorbed_power_w,
                jointed.mean_absorbed_power_w,
            ),
            (
                "buoy amplitude",
                locked.buoy_amplitude_m,
                jointed.buoy_amplitude_m,
            ),
        ] {
            eprintln!("tilt {tilt}°: {name} {a} on locked axes, {b} on joints");
            assert!(rel(a, b) < 2e-5, "tilt {tilt}°: {name} {a} against {b}");
        }
        assert_eq!(locked.clutch_engagements, jointed.clutch_engagements);
        for s in [&locked, &jointed] {
            eprintln!(
                "tilt {tilt}°: audit residual {:.2e}, in the window {:.2e}",
                s.energy_audit.residual_fraction, s.window_energy.residual_fraction
            );
            assert!(s.window_energy.residual_fraction.abs() < 1e-4, "{s:?}");
        }
        // The whole run's books close as before on the fixed frame (the servo's frame
        // swings through the start-up: its audit is the servo tests' concern).
        assert!(
            locked.energy_audit.residual_fraction.abs() < 1e-4,
            "{locked:?}"
        );
    }
}

/// The 5 ms step against 2 ms: the generated energy within 0.2 % on the study's cases
/// with the ideal mechanism and with a 0.25 mm backlash (measured: 0.04–0.16 %; the
/// fixed step places clutch hand-overs, stick–slip and impacts on its grid), and both
/// audits closed to 1e-4. With ch4's HFW branch the model steps at most
/// [`twin::multibody::HFW_MAX_DT_S`], judged against 1 ms.
#[test]
fn the_5_ms_step_generates_what_the_2_ms_step_does() {
    let cases: [(&str, &[&str]); 8] = [
        ("ch3-case1", &[]),
        ("ch3-case2", &[]),
        ("ch3-case3", &[]),
        ("ch4-regular-case2", &[]),
        ("ch5-case1", &[]),
        ("ch5-case2", &[]),
        ("ch5-case3", &[]),
        ("ch3-case2", &["pto.backlash_m=0.00025"]),
    ];
    for (case, set) in cases {
        // The scenario's step bounds the coupling solve's: 5 ms here.
        let mut set = set.to_vec();
        set.push("simulation.dt_s=0.005");
        let setup = run::setup(&scenario(&format!("thesis/{case}.toml"), &set)).unwrap();
        let at = |dt_s: f64| {
            let params = CouplingParams {
                dt_s,
                ..CouplingParams::default()
            };
            let mut model = twin::multibody::build(&setup, params).unwrap();
            run::drive(
                &mut model,
                &setup,
                &mut twin::model::NoHooks,
                &mut NoObserver,
            )
            .unwrap()
            .summary
        };
        let hfw = case.starts_with("ch4");
        let (fine, coarse) = (at(if hfw { 1e-3 } else { 2e-3 }), at(5e-3));
        let step_s = if hfw {
            twin::multibody::HFW_MAX_DT_S
        } else {
            5e-3
        };
        assert_eq!(coarse.multibody.unwrap().dt_s, step_s, "{case}");
        let de = rel(coarse.generated_energy_j, fine.generated_energy_j);
        // Ch4's rig has the HFW on the rack (locked here at its empty 112 kg): its rack
        // mesh rings at √(k (1/m_s + 1/(M + A))) ≈ 250 rad/s, ω·h = 0.6 at 2.5 ms.
        eprintln!("{case} {set:?}: {de:.2e}");
        let tolerance = 2e-3;
        assert!(
            de < tolerance,
            "{case} {set:?}: {} J at its step, {} J at the finer one",
            coarse.generated_energy_j,
            fine.generated_energy_j
        );
        for s in [&fine, &coarse] {
            assert!(
                s.energy_audit.residual_fraction < 1e-4,
                "{case}: {:?}",
                s.energy_audit
            );
        }
    }
}
