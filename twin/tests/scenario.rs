//! Tests of `twin::scenario`: the shipped files, overrides, and every kind of bad input.
// Tests may unwrap: a panic is a test failure with its message.
// 3.142 rad/s is the study's rounded case-1 frequency, not an approximation of π.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::approx_constant)]

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use twin::scenario::{Depth, Hydrostatics, Radiation, Scenario, ScenarioError, SpectrumSpec, Wave};

fn scenarios_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios")
}

fn thesis(name: &str) -> PathBuf {
    scenarios_dir().join("thesis").join(name)
}

fn load(path: &Path) -> Scenario {
    Scenario::load(path, &[]).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn sets(items: &[&str]) -> Vec<String> {
    items.iter().map(|s| s.to_string()).collect()
}

/// The smallest valid scenario: only the required keys.
const MINIMAL: &str = r#"
[simulation]
duration_s = 60.0
dt_s = 0.002
window_s = 25.0

[wave]
kind = "regular"
height_m = 0.17
frequency_rad_s = 2.618

[buoy]
mass_kg = 78.0
"#;

fn parse(text: &str, overrides: &[&str]) -> Result<Scenario, ScenarioError> {
    Scenario::from_str(text, None, &sets(overrides))
}

fn parse_err(text: &str, overrides: &[&str]) -> String {
    match parse(text, overrides) {
        Ok(s) => panic!("expected an error, got {s:?}"),
        Err(e) => e.to_string(),
    }
}

/// Writes `text` to a file called `name` and loads it, expecting an error.
fn file_err(name: &str, text: &str, overrides: &[&str]) -> (String, ScenarioError) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    match Scenario::load(&path, &sets(overrides)) {
        Ok(s) => panic!("expected an error, got {s:?}"),
        Err(e) => (e.to_string(), e),
    }
}

/// 1-based line of the first line of `text` containing `needle`.
fn line_with(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

/// `MINIMAL` with `old` replaced by `new` (which must occur).
fn minimal_with(old: &str, new: &str) -> String {
    assert!(MINIMAL.contains(old), "{old}");
    MINIMAL.replacen(old, new, 1)
}

/// Checks that an error from a file names the file, the key and its line.
fn assert_in_file(name: &str, text: &str, needle: &str, key: &str, expected: &[&str]) {
    let (msg, err) = file_err(name, text, &[]);
    assert!(msg.contains(name), "no file name in {msg}");
    assert!(msg.contains(key), "no key {key} in {msg}");
    let line = line_with(text, needle);
    assert_eq!(err.line(), Some(line), "{msg}");
    assert!(
        msg.contains(&format!("{name}:{line}:")),
        "no line {line} in {msg}"
    );
    for e in expected {
        assert!(msg.contains(e), "no {e:?} in {msg}");
    }
}

// ---- shipped files --------------------------------------------------------------------

#[test]
fn every_shipped_scenario_loads() {
    let mut files: Vec<PathBuf> = Vec::new();
    for dir in [scenarios_dir(), scenarios_dir().join("thesis")] {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                files.push(p);
            }
        }
    }
    files.sort();
    assert!(files.len() >= 11, "{files:?}");
    for f in &files {
        assert_eq!(
            f.extension().and_then(|e| e.to_str()),
            Some("toml"),
            "{f:?}"
        );
        let s = load(f);
        let text = std::fs::read_to_string(f).unwrap();
        assert!(text.starts_with("# "), "{f:?}: no header comment");
        assert!(
            text.contains("MODEL.md"),
            "{f:?}: header does not cite MODEL.md"
        );
        assert!(
            text.contains("hydro_database"),
            "{f:?}: hydro_database must be given"
        );
        assert_eq!(s.source.as_deref(), Some(f.as_path()));
        let draft = s.draft_m().unwrap();
        let deepest = s.buoy.hull.max_draft_m(s.buoy.radius_m);
        assert!(draft > 0.0 && draft <= deepest, "{f:?}: {draft}");
    }
}

#[test]
fn chapter3_cases_match_the_table() {
    let table = [(1, 0.084, 3.142), (2, 0.170, 2.618), (3, 0.151, 2.244)];
    for (case, h, w) in table {
        let s = load(&thesis(&format!("ch3-case{case}.toml")));
        assert_eq!(
            s.wave,
            Wave::Regular {
                height_m: h,
                frequency_rad_s: w
            }
        );
        assert_eq!(s.buoy.mass_kg, 78.0);
        assert_eq!(s.buoy.radius_m, 0.6);
        // Calibrated by `wec validate --calibrate` (docs/validation/validation.md): C_d, the
        // mesh efficiency and the clutch drag; the chapter-5 flywheel the data favour.
        assert_eq!(s.buoy.drag_coefficient, 0.2);
        assert_eq!(s.pto.flywheel_inertia_kg_m2, 0.175);
        assert_eq!(s.pto.losses.rack_mesh_efficiency, 0.918);
        assert_eq!(s.pto.losses.clutch_drag_torque_n_m, 0.05);
        assert_eq!(s.pto.load_coefficient, 0.1);
        assert!(s.pto.enabled);
        assert_eq!(s.water.depth_m, Depth::Finite(1.2));
        assert_eq!(s.simulation.duration_s, 60.0);
        assert_eq!(s.simulation.window_s, 25.0);
        assert_eq!(s.simulation.dt_s, 0.02);
        assert_eq!(s.simulation.ramp_s, 10.0);
        assert_eq!(s.hydro.radiation, Radiation::Memory);
        assert_eq!(s.hydro.hydrostatics, Hydrostatics::SphereCap);
        let db = s.buoy.hydro_database.unwrap();
        assert!(db.ends_with("buoy_r0.6_h1.2"), "{db:?}");
        // Resolved against the scenario's folder: assets/scenarios/thesis/../../hydro.
        assert_eq!(db, thesis("../../hydro/buoy_r0.6_h1.2"));
    }
}

#[test]
fn chapter5_cases_match_the_text() {
    let table = [(1, 0.096, 3.142), (2, 0.150, 2.618), (3, 0.156, 2.244)];
    for (case, h, w) in table {
        let s = load(&thesis(&format!("ch5-case{case}.toml")));
        assert_eq!(
            s.wave,
            Wave::Regular {
                height_m: h,
                frequency_rad_s: w
            }
        );
        assert_eq!(s.buoy.mass_kg, 178.0);
        assert_eq!(s.pto.flywheel_inertia_kg_m2, 0.175);
        assert_eq!(s.pto.load_coefficient, 0.1);
        assert_eq!(s.simulation.window_s, 25.0);
    }
}

#[test]
fn free_decay_is_still_water_without_pto() {
    let s = load(&thesis("free-decay.toml"));
    assert_eq!(s.wave, Wave::Still);
    assert!(!s.pto.enabled);
    assert_eq!(s.buoy.mass_kg, 78.0);
    assert_eq!(s.buoy.initial_position_m, 0.05);
    assert_eq!(s.simulation.duration_s, 20.0);
    assert_eq!(s.simulation.window_s, 20.0);
}

#[test]
fn oes_sphere_floats_half_submerged_in_deep_water() {
    let path = scenarios_dir().join("oes-sphere-decay.toml");
    let s = load(&path);
    assert_eq!(s.water.depth_m, Depth::Infinite);
    assert!(s.water.depth_m.metres().is_infinite());
    assert_eq!(s.buoy.radius_m, 5.0);
    let hemisphere_kg = 1000.0 * 2.0 / 3.0 * PI * 125.0;
    assert!(
        (s.buoy.mass_kg - hemisphere_kg).abs() < 1e-6,
        "{}",
        s.buoy.mass_kg
    );
    assert!((s.draft_m().unwrap() - 5.0).abs() < 1e-9);
    assert_eq!(s.buoy.hull, twin::scenario::HullShape::Sphere);
    assert_eq!(s.buoy.initial_position_m, 1.0);
    assert!(!s.pto.enabled);
    assert_eq!(s.wave, Wave::Still);
    assert_eq!(s.simulation.dt_s, 0.01);
    assert_eq!(
        (s.simulation.duration_s, s.simulation.window_s),
        (40.0, 40.0)
    );
    assert_eq!(
        s.buoy.hydro_database.unwrap(),
        scenarios_dir().join("../reference/wamit/sphere_deep.out")
    );
    assert!(scenarios_dir()
        .join("../reference/wamit/sphere_deep.out")
        .is_file());
}

// ---- defaults and conversions ---------------------------------------------------------

#[test]
fn defaults_are_the_study_values() {
    let s = parse(MINIMAL, &[]).unwrap();
    assert_eq!(s.simulation.ramp_s, 10.0);
    assert_eq!(s.simulation.output_interval_s, 0.01);
    assert_eq!(s.water.depth_m, Depth::Finite(1.2));
    assert_eq!(s.water.density_kg_m3, 1000.0);
    assert_eq!(s.water.gravity_m_s2, 9.81);
    assert_eq!(s.buoy.radius_m, 0.6);
    assert_eq!(s.buoy.initial_position_m, 0.0);
    assert_eq!(s.buoy.initial_velocity_m_s, 0.0);
    assert_eq!(s.buoy.drag_coefficient, 0.0);
    assert_eq!(s.buoy.hydro_database, None);
    assert_eq!(s.hydro.radiation, Radiation::Memory);
    assert_eq!(s.hydro.hydrostatics, Hydrostatics::SphereCap);
    assert_eq!(s.pto, twin::scenario::Pto::default());
    assert!(s.pto.enabled);
    assert_eq!(s.pto.pinion_radius_m, 0.05);
    assert_eq!(s.pto.gear_ratio, 4.0);
    assert_eq!(s.pto.flywheel_inertia_kg_m2, 0.0175);
    assert_eq!(s.pto.load_coefficient, 0.1);
    assert_eq!(s.pto.backlash_m, 0.0);
    assert_eq!(s.pto.linear_damping_n_s_m, None);
    assert_eq!(s.pto.brake.breakaway_torque_n_m, 0.15);
    assert_eq!(s.pto.brake.coulomb_torque_n_m, 0.11);
    assert_eq!(s.pto.brake.velocity_coefficient_s_rad, 10.0);
    assert_eq!(s.pto.friction.breakaway_force_n, 30.55);
    assert_eq!(s.pto.friction.coulomb_force_n, 22.51);
    assert_eq!(s.pto.friction.velocity_coefficient_s_m, 10.0);
    assert_eq!(s.pto.friction.viscous_coefficient_n_s_m, 0.01);
    assert_eq!(s.frame.tilt_deg, 0.0);
    assert_eq!(s.source, None);
}

#[test]
fn period_is_converted_to_frequency() {
    let text = minimal_with("frequency_rad_s = 2.618", "period_s = 2.4");
    let s = parse(&text, &[]).unwrap();
    let Wave::Regular {
        height_m,
        frequency_rad_s,
    } = s.wave
    else {
        panic!("{:?}", s.wave)
    };
    assert_eq!(height_m, 0.17);
    assert!((frequency_rad_s - 2.0 * PI / 2.4).abs() < 1e-12);
}

#[test]
fn integers_are_accepted_for_numbers() {
    let text = minimal_with("duration_s = 60.0", "duration_s = 60");
    assert_eq!(parse(&text, &[]).unwrap().simulation.duration_s, 60.0);
}

#[test]
fn irregular_waves_take_defaults_and_spectra() {
    let text = minimal_with(
        "kind = \"regular\"\nheight_m = 0.17\nfrequency_rad_s = 2.618",
        "kind = \"irregular\"",
    );
    let s = parse(&text, &[]).unwrap();
    assert_eq!(
        s.wave,
        Wave::Irregular {
            spectrum: SpectrumSpec::PiersonMoskowitzWind {
                wind_speed_m_s: 3.0
            },
            omega_min_rad_s: 1.5,
            omega_max_rad_s: 4.0,
            components: 200,
            seed: 1
        }
    );
    let s = parse(
        &text,
        &[
            "wave.spectrum=jonswap",
            "wave.significant_height_m=0.1",
            "wave.peak_period_s=2.5",
            "wave.components=50",
            "wave.seed=7",
        ],
    )
    .unwrap();
    assert_eq!(
        s.wave,
        Wave::Irregular {
            spectrum: SpectrumSpec::Jonswap {
                significant_height_m: 0.1,
                peak_period_s: 2.5,
                gamma: 3.3
            },
            omega_min_rad_s: 1.5,
            omega_max_rad_s: 4.0,
            components: 50,
            seed: 7
        }
    );
    let s = parse(
        &text,
        &["wave.significant_height_m=0.1", "wave.peak_period_s=2.5"],
    )
    .unwrap();
    let Wave::Irregular { spectrum, .. } = s.wave else {
        panic!()
    };
    assert_eq!(
        spectrum,
        SpectrumSpec::PiersonMoskowitz {
            significant_height_m: 0.1,
            peak_period_s: 2.5
        }
    );
}

#[test]
fn measured_csv_is_resolved_against_the_scenario_folder() {
    let text = minimal_with(
        "kind = \"regular\"\nheight_m = 0.17\nfrequency_rad_s = 2.618",
        "kind = \"measured\"\nelevation_csv = \"records/run3.csv\"",
    );
    let origin = Path::new("/data/scenarios/mine.toml");
    let s = Scenario::from_str(&text, Some(origin), &[]).unwrap();
    assert_eq!(
        s.wave,
        Wave::Measured {
            elevation_csv: PathBuf::from("/data/scenarios/records/run3.csv")
        }
    );
    // Without a file, relative to the current directory.
    let s = parse(&text, &[]).unwrap();
    assert_eq!(
        s.wave,
        Wave::Measured {
            elevation_csv: PathBuf::from("records/run3.csv")
        }
    );
    // From --set: relative to the current directory, made absolute.
    let s = Scenario::from_str(&text, Some(origin), &sets(&["wave.elevation_csv=x.csv"])).unwrap();
    let cwd = std::env::current_dir().unwrap();
    assert_eq!(
        s.wave,
        Wave::Measured {
            elevation_csv: cwd.join("x.csv")
        }
    );
}

#[test]
fn mass_at_the_floating_limit_is_allowed() {
    let limit = 1000.0 * 2.0 / 3.0 * PI * 0.6_f64.powi(3);
    let text = minimal_with("mass_kg = 78.0", &format!("mass_kg = {limit}"));
    let s = parse(&text, &[]).unwrap();
    assert!((s.draft_m().unwrap() - 0.6).abs() < 1e-12);
    let s = parse(MINIMAL, &[]).unwrap();
    let d = s.draft_m().unwrap();
    // Cap volume π d² (3a − d)/3 displaces the mass.
    let v = PI * d * d * (3.0 * 0.6 - d) / 3.0;
    assert!((v * 1000.0 - 78.0).abs() < 1e-9);
}

// ---- overrides ------------------------------------------------------------------------

#[test]
fn overrides_change_values() {
    let s = parse(
        MINIMAL,
        &[
            "buoy.mass_kg=178",
            "pto.flywheel_inertia_kg_m2 = 0.175",
            "pto.enabled=false",
            "hydro.radiation=constant",
            "hydro.hydrostatics=\"linear\"",
            "water.depth_m=inf",
            "pto.brake.coulomb_torque_n_m=0.2",
            "pto.friction.viscous_coefficient_n_s_m=0.5",
            "frame.tilt_deg=10",
            "simulation.dt_s=1e-3",
            "buoy.hydro_database=/abs/db",
            "pto.linear_damping_n_s_m=1000",
        ],
    )
    .unwrap();
    assert_eq!(s.buoy.mass_kg, 178.0);
    assert_eq!(s.pto.flywheel_inertia_kg_m2, 0.175);
    assert!(!s.pto.enabled);
    assert_eq!(s.hydro.radiation, Radiation::Constant);
    assert_eq!(s.hydro.hydrostatics, Hydrostatics::Linear);
    assert_eq!(s.water.depth_m, Depth::Infinite);
    assert_eq!(s.pto.brake.coulomb_torque_n_m, 0.2);
    assert_eq!(s.pto.brake.breakaway_torque_n_m, 0.15);
    assert_eq!(s.pto.friction.viscous_coefficient_n_s_m, 0.5);
    assert_eq!(s.frame.tilt_deg, 10.0);
    assert_eq!(s.simulation.dt_s, 1e-3);
    assert_eq!(s.buoy.hydro_database, Some(PathBuf::from("/abs/db")));
    assert_eq!(s.pto.linear_damping_n_s_m, Some(1000.0));
    assert!(s.text.contains("# --set pto.brake.coulomb_torque_n_m=0.2"));
}

#[test]
fn overrides_of_a_shipped_file() {
    let s = Scenario::load(
        &thesis("ch3-case2.toml"),
        &sets(&[
            "pto.load_coefficient=0.2",
            "wave.kind=still",
            "water.depth_m=\"inf\"",
        ]),
    )
    .unwrap();
    assert_eq!(s.pto.load_coefficient, 0.2);
    // Changing the kind with --set drops the file's now-unused wave keys.
    assert_eq!(s.wave, Wave::Still);
    assert_eq!(s.water.depth_m, Depth::Infinite);
}

#[test]
fn overriding_the_period_replaces_the_files_frequency() {
    let s = parse(MINIMAL, &["wave.period_s=2"]).unwrap();
    assert_eq!(
        s.wave,
        Wave::Regular {
            height_m: 0.17,
            frequency_rad_s: PI
        }
    );
    // Both given with --set is still an error.
    let msg = parse_err(MINIMAL, &["wave.period_s=2", "wave.frequency_rad_s=3"]);
    assert!(
        msg.contains("wave.period_s") && msg.contains("both"),
        "{msg}"
    );
}

#[test]
fn overrides_can_supply_required_keys() {
    let text = MINIMAL.replace("mass_kg = 78.0", "");
    let s = parse(&text, &["buoy.mass_kg=100"]).unwrap();
    assert_eq!(s.buoy.mass_kg, 100.0);
}

#[test]
fn text_is_deterministic_and_reloads() {
    let path = thesis("ch5-case2.toml");
    let ov = sets(&["pto.load_coefficient=0.3", "frame.tilt_deg=5"]);
    let a = Scenario::load(&path, &ov).unwrap();
    let b = Scenario::load(&path, &ov).unwrap();
    assert_eq!(a.text, b.text);
    assert_eq!(a, b);
    assert!(a.text.contains("load_coefficient = 0.3"), "{}", a.text);
    // The text is the scenario as run: loading it from the same place gives the same values.
    let c = Scenario::from_str(&a.text, Some(&path), &[]).unwrap();
    assert_eq!(
        (
            &c.simulation,
            &c.water,
            &c.wave,
            &c.buoy,
            &c.hydro,
            &c.pto,
            &c.frame
        ),
        (
            &a.simulation,
            &a.water,
            &a.wave,
            &a.buoy,
            &a.hydro,
            &a.pto,
            &a.frame
        )
    );
    // Different overrides, different text.
    let d = Scenario::load(&path, &sets(&["pto.load_coefficient=0.4"])).unwrap();
    assert_ne!(a.text, d.text);
}

// ---- bad input: keys and types --------------------------------------------------------

#[test]
fn unknown_key_without_unit_says_missing_unit() {
    let text = minimal_with("height_m = 0.17", "height = 0.17");
    assert_in_file(
        "bad-height.toml",
        &text,
        "height = 0.17",
        "wave.height",
        &[
            "missing unit: did you mean height_m?",
            "frequency_rad_s",
            "kind",
        ],
    );
    let text = minimal_with("mass_kg = 78.0", "mass = 78.0");
    assert_in_file(
        "bad-mass.toml",
        &text,
        "mass = 78.0",
        "buoy.mass",
        &["missing unit: did you mean mass_kg?", "radius_m"],
    );
}

#[test]
fn unknown_key_lists_the_allowed_keys() {
    let text = format!("{MINIMAL}\n[pto.brake]\nbreakaway_torque_n_m = 0.15\nstiction = 1.0\n");
    assert_in_file(
        "bad-brake.toml",
        &text,
        "stiction",
        "pto.brake.stiction",
        &[
            "breakaway_torque_n_m",
            "coulomb_torque_n_m",
            "velocity_coefficient_s_rad",
        ],
    );
    let text = format!("{MINIMAL}\n[motor]\nkv = 1\n");
    assert_in_file(
        "bad-section.toml",
        &text,
        "[motor]",
        "motor",
        &["unknown section", "simulation", "frame"],
    );
    let text = minimal_with("height_m = 0.17", "height_cm = 17");
    assert_in_file(
        "bad-unit.toml",
        &text,
        "height_cm",
        "wave.height_cm",
        &["wrong unit", "height_m"],
    );
}

#[test]
fn wrong_type_names_key_and_line() {
    let text = minimal_with("mass_kg = 78.0", "mass_kg = \"heavy\"");
    assert_in_file(
        "bad-type.toml",
        &text,
        "mass_kg",
        "buoy.mass_kg",
        &["expected a number"],
    );
    let text = format!("{MINIMAL}\n[pto]\nenabled = \"yes\"\n");
    assert_in_file("bad-bool.toml", &text, "enabled", "pto.enabled", &["bool"]);
    let text = format!("{MINIMAL}\n[hydro]\nradiation = \"magic\"\n");
    assert_in_file(
        "bad-variant.toml",
        &text,
        "radiation",
        "hydro.radiation",
        &["memory", "constant"],
    );
    let text = format!("{MINIMAL}\n[water]\ndepth_m = \"shallow\"\n");
    assert_in_file(
        "bad-depth.toml",
        &text,
        "depth_m",
        "water.depth_m",
        &["inf"],
    );
}

#[test]
fn syntax_error_names_file_and_line() {
    let text = format!("{MINIMAL}\n[frame]\ntilt_deg = = 3\n");
    let (msg, err) = file_err("syntax.toml", &text, &[]);
    let line = line_with(&text, "tilt_deg");
    assert!(matches!(err, ScenarioError::Syntax { .. }), "{msg}");
    assert!(msg.contains(&format!("syntax.toml:{line}:")), "{msg}");
    let msg = parse_err("a = ", &[]);
    assert!(msg.contains("<scenario>:1:"), "{msg}");
}

#[test]
fn missing_required_keys_are_named() {
    for (old, key) in [
        ("duration_s = 60.0", "simulation.duration_s"),
        ("dt_s = 0.002", "simulation.dt_s"),
        ("window_s = 25.0", "simulation.window_s"),
        ("kind = \"regular\"", "wave.kind"),
        ("mass_kg = 78.0", "buoy.mass_kg"),
    ] {
        let msg = parse_err(&minimal_with(old, ""), &[]);
        assert!(msg.contains(key), "{msg}");
        assert!(msg.contains("missing required key"), "{msg}");
        assert!(msg.contains("<scenario>"), "{msg}");
    }
}

#[test]
fn bad_set_is_reported_as_set() {
    let (msg, err) = file_err("ok.toml", MINIMAL, &["buoy.colour=red"]);
    assert!(msg.contains("ok.toml"), "{msg}");
    assert!(msg.contains("--set buoy.colour=red"), "{msg}");
    assert!(msg.contains("buoy.colour"), "{msg}");
    assert!(msg.contains("mass_kg"), "{msg}");
    assert_eq!(err.line(), None);

    let (msg, _) = file_err("ok.toml", MINIMAL, &["buoy.mass=100"]);
    assert!(msg.contains("missing unit: did you mean mass_kg?"), "{msg}");

    let (msg, err) = file_err("ok.toml", MINIMAL, &["buoy.mass_kg"]);
    assert!(matches!(err, ScenarioError::Override { .. }), "{msg}");
    assert!(
        msg.contains("ok.toml") && msg.contains("buoy.mass_kg"),
        "{msg}"
    );
    assert!(msg.contains("no `=`"), "{msg}");

    let msg = parse_err(MINIMAL, &["gizmo.size=3"]);
    assert!(
        msg.contains("--set gizmo.size=3") && msg.contains("unknown section"),
        "{msg}"
    );

    let msg = parse_err(MINIMAL, &["buoy..mass_kg=3"]);
    assert!(msg.contains("empty part"), "{msg}");

    let msg = parse_err(MINIMAL, &["buoy.mass_kg=heavy"]);
    assert!(
        msg.contains("--set buoy.mass_kg=heavy") && msg.contains("expected a number"),
        "{msg}"
    );

    let msg = parse_err(MINIMAL, &["buoy.mass_kg.x=3"]);
    assert!(msg.contains("not a table"), "{msg}");

    // A value out of range from --set names the --set, not a line of the file.
    let (msg, err) = file_err("ok.toml", MINIMAL, &["buoy.mass_kg=-1"]);
    assert!(
        msg.contains("--set buoy.mass_kg=-1") && msg.contains("buoy.mass_kg"),
        "{msg}"
    );
    assert_eq!(err.line(), None);
}

// ---- bad input: values ----------------------------------------------------------------

/// Each case: the line in MINIMAL (or appended) to change, its replacement, the key
/// expected in the message, and a phrase of the message.
#[test]
fn out_of_range_values_name_key_file_and_line() {
    let cases: &[(&str, &str, &str, &str)] = &[
        ("mass_kg = 78.0", "mass_kg = 0.0", "buoy.mass_kg", "> 0"),
        ("mass_kg = 78.0", "mass_kg = -5.0", "buoy.mass_kg", "> 0"),
        (
            "mass_kg = 78.0",
            "mass_kg = 500.0",
            "buoy.mass_kg",
            "452.39 kg",
        ),
        ("dt_s = 0.002", "dt_s = 0.0", "simulation.dt_s", "> 0"),
        ("dt_s = 0.002", "dt_s = -0.001", "simulation.dt_s", "> 0"),
        (
            "dt_s = 0.002",
            "dt_s = 0.1",
            "simulation.dt_s",
            "too large for stability",
        ),
        (
            "duration_s = 60.0",
            "duration_s = -1.0",
            "simulation.duration_s",
            "> 0",
        ),
        (
            "window_s = 25.0",
            "window_s = 61.0",
            "simulation.window_s",
            "duration_s",
        ),
        (
            "window_s = 25.0",
            "window_s = 0.0",
            "simulation.window_s",
            "> 0",
        ),
        ("height_m = 0.17", "height_m = 0.0", "wave.height_m", "> 0"),
        ("height_m = 0.17", "height_m = -0.1", "wave.height_m", "> 0"),
        (
            "frequency_rad_s = 2.618",
            "frequency_rad_s = 2.618\nperiod_s = 2.4",
            "wave.period_s",
            "both",
        ),
        (
            "mass_kg = 78.0",
            "mass_kg = 78.0\nradius_m = 0.0",
            "buoy.radius_m",
            "> 0",
        ),
        (
            "mass_kg = 78.0",
            "mass_kg = 78.0\ndrag_coefficient = -1.0",
            "buoy.drag_coefficient",
            "≥ 0",
        ),
    ];
    for (i, (old, new, key, phrase)) in cases.iter().enumerate() {
        let text = minimal_with(old, new);
        let needle = new.lines().last().unwrap();
        let name = format!("case{i}.toml");
        assert_in_file(&name, &text, needle, key, &[phrase]);
    }
}

#[test]
fn out_of_range_values_in_appended_tables() {
    let cases: &[(&str, &str, &str)] = &[
        ("[water]\ndensity_kg_m3 = 0.0", "water.density_kg_m3", "> 0"),
        (
            "[water]\ndensity_kg_m3 = -1000.0",
            "water.density_kg_m3",
            "> 0",
        ),
        ("[water]\ndepth_m = -1.0", "water.depth_m", "> 0"),
        ("[water]\ngravity_m_s2 = 0.0", "water.gravity_m_s2", "> 0"),
        (
            "[pto]\nflywheel_inertia_kg_m2 = 0.0",
            "pto.flywheel_inertia_kg_m2",
            "> 0",
        ),
        (
            "[pto]\nflywheel_inertia_kg_m2 = -0.1",
            "pto.flywheel_inertia_kg_m2",
            "> 0",
        ),
        ("[pto]\npinion_radius_m = 0.0", "pto.pinion_radius_m", "> 0"),
        ("[pto]\ngear_ratio = -4.0", "pto.gear_ratio", "> 0"),
        ("[pto]\ngear_ratio = 0", "pto.gear_ratio", "> 0"),
        (
            "[pto]\nload_coefficient = -0.1",
            "pto.load_coefficient",
            "≥ 0",
        ),
        ("[pto]\nbacklash_m = -0.001", "pto.backlash_m", "≥ 0"),
        (
            "[pto]\nlinear_damping_n_s_m = -1.0",
            "pto.linear_damping_n_s_m",
            "≥ 0",
        ),
        (
            "[pto.brake]\ncoulomb_torque_n_m = -0.1",
            "pto.brake.coulomb_torque_n_m",
            "≥ 0",
        ),
        (
            "[pto.friction]\nbreakaway_force_n = -1.0",
            "pto.friction.breakaway_force_n",
            "≥ 0",
        ),
        (
            "[frame]\ntilt_deg = 90.0",
            "frame.tilt_deg",
            "0 ≤ tilt_deg < 90",
        ),
        (
            "[frame]\ntilt_deg = -1.0",
            "frame.tilt_deg",
            "0 ≤ tilt_deg < 90",
        ),
    ];
    for (i, (table, key, phrase)) in cases.iter().enumerate() {
        let text = format!("{MINIMAL}\n{table}\n");
        let needle = table.lines().last().unwrap();
        let name = format!("table{i}.toml");
        assert_in_file(&name, &text, needle, key, &[phrase]);
    }
}

#[test]
fn simulation_grid_checks() {
    // dt longer than the run.
    let text = minimal_with("duration_s = 60.0", "duration_s = 0.01")
        .replace("window_s = 25.0", "window_s = 0.01");
    let text = text.replace("dt_s = 0.002", "dt_s = 0.02");
    assert_in_file(
        "short.toml",
        &text,
        "dt_s",
        "simulation.dt_s",
        &["duration_s"],
    );
    // Output sampled faster than the step is accepted (samples inside the steps).
    let text = minimal_with(
        "window_s = 25.0",
        "window_s = 25.0\noutput_interval_s = 0.001",
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.toml");
    std::fs::write(&path, &text).unwrap();
    let scn = Scenario::load(&path, &[]).unwrap();
    assert!(scn.simulation.output_interval_s < scn.simulation.dt_s);
    let text = minimal_with(
        "window_s = 25.0",
        "window_s = 25.0\noutput_interval_s = -0.01",
    );
    assert_in_file(
        "out.toml",
        &text,
        "output_interval_s",
        "simulation.output_interval_s",
        &["> 0"],
    );
    let text = minimal_with("window_s = 25.0", "window_s = 25.0\nramp_s = -1.0");
    assert_in_file("ramp.toml", &text, "ramp_s", "simulation.ramp_s", &["≥ 0"]);
}

#[test]
fn regular_wave_needs_one_of_period_and_frequency() {
    let text = minimal_with("frequency_rad_s = 2.618", "");
    let msg = parse_err(&text, &[]);
    assert!(msg.contains("wave.frequency_rad_s"), "{msg}");
    assert!(msg.contains("period_s") && msg.contains("neither"), "{msg}");
    assert!(msg.contains("<scenario>"), "{msg}");
    let text = minimal_with("frequency_rad_s = 2.618", "period_s = 0.0");
    assert_in_file("period.toml", &text, "period_s", "wave.period_s", &["> 0"]);
}

#[test]
fn keys_that_do_not_apply_to_the_wave_kind_are_errors() {
    let text = minimal_with("kind = \"regular\"", "kind = \"still\"");
    assert_in_file(
        "still.toml",
        &text,
        "height_m",
        "wave.height_m",
        &["does not apply", "still"],
    );
}

const IRREGULAR: &str = r#"
[simulation]
duration_s = 600.0
dt_s = 0.01
window_s = 500.0

[wave]
kind = "irregular"
spectrum = "jonswap"
significant_height_m = 0.1
peak_period_s = 2.5
gamma = 3.3
omega_min_rad_s = 1.5
omega_max_rad_s = 4.0

[buoy]
mass_kg = 78.0
"#;

#[test]
fn irregular_band_and_gamma_checks() {
    assert!(parse(IRREGULAR, &[]).is_ok());
    let text = IRREGULAR.replace("omega_min_rad_s = 1.5", "omega_min_rad_s = 4.0");
    assert_in_file(
        "band.toml",
        &text,
        "omega_min_rad_s",
        "wave.omega_min_rad_s",
        &["omega_max_rad_s", "below"],
    );
    let text = IRREGULAR.replace("omega_min_rad_s = 1.5", "omega_min_rad_s = 5.0");
    assert_in_file(
        "band2.toml",
        &text,
        "omega_min_rad_s",
        "wave.omega_min_rad_s",
        &["band"],
    );
    let text = IRREGULAR.replace("gamma = 3.3", "gamma = 0.5");
    assert_in_file("gamma.toml", &text, "gamma", "wave.gamma", &["≥ 1"]);
    let text = IRREGULAR.replace("significant_height_m = 0.1", "significant_height_m = -0.1");
    assert_in_file(
        "hs.toml",
        &text,
        "significant_height_m",
        "wave.significant_height_m",
        &["> 0"],
    );
    // A JONSWAP spectrum has no wind speed.
    let text = IRREGULAR.replace("gamma = 3.3", "gamma = 3.3\nwind_speed_m_s = 3.0");
    assert_in_file(
        "wind.toml",
        &text,
        "wind_speed_m_s",
        "wave.wind_speed_m_s",
        &["does not apply", "jonswap"],
    );
    let msg = parse_err(IRREGULAR, &["wave.components=0"]);
    assert!(
        msg.contains("wave.components") && msg.contains("≥ 1"),
        "{msg}"
    );
    let msg = parse_err(IRREGULAR, &["wave.gamma=0.9"]);
    assert!(
        msg.contains("--set wave.gamma=0.9") && msg.contains("wave.gamma"),
        "{msg}"
    );
}

#[test]
fn sinking_mass_says_the_limit_for_the_water() {
    let msg = parse_err(MINIMAL, &["buoy.mass_kg=450", "water.density_kg_m3=900"]);
    // 900 · ⅔π·0.6³ = 407.15 kg
    assert!(msg.contains("407.15 kg"), "{msg}");
    assert!(msg.contains("sink"), "{msg}");
}
