//! Fuzz entry points: each function feeds arbitrary bytes to one of the twin's real
//! parsers and must return normally whatever the bytes (an error from the parser is a
//! normal return; a panic is a bug). The afl binaries of `fuzz/` and the workspace's
//! corpus replay test (`tests/fuzz_corpus.rs`) call these and nothing else, so a fix
//! found by fuzzing is checked by `cargo test`.
//!
//! Where it is cheap an entry also asserts an invariant of what parsed (and so panics,
//! which the fuzzer reports, when it does not hold).

use std::path::Path;
use std::sync::OnceLock;

use crate::hydro::database::{Dimensions, HydroDatabase};
use crate::hydro::mesh::HullMesh;
use crate::hydro::{wamit, Dof};
use crate::mechanism::Mechanism;
use crate::model::Model;
use crate::multibody::{self, CouplingParams};
use crate::pto::PtoModel;
use crate::scenario::Scenario;
use crate::setup::{self, Setup};

/// The bytes as text, if they are UTF-8 (every text parser here takes `&str`).
fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// The scenario parser: TOML text, then `--set` overrides, then validation.
///
/// Input: the scenario text, optionally followed by a NUL byte and overrides, one
/// `dotted.key=value` a line. A scenario that loads is written back
/// ([`Scenario::text`]) and read again: it must give the same scenario and the same text.
pub fn scenario(data: &[u8]) {
    let Some(s) = text(data) else { return };
    let (toml_text, overrides) = match s.split_once('\0') {
        Some((t, o)) => (t, o.lines().map(str::to_string).collect::<Vec<_>>()),
        None => (s, Vec::new()),
    };
    let Ok(first) = Scenario::from_str(toml_text, None, &overrides) else {
        return;
    };
    let again = match Scenario::from_str(&first.text, None, &[]) {
        Ok(again) => again,
        Err(e) => panic!(
            "the scenario as run does not load again: {e}\n{}",
            first.text
        ),
    };
    // The header names the overrides, so the texts differ when there were some.
    if overrides.is_empty() {
        assert_eq!(
            again.text, first.text,
            "the canonical text is not a fixed point"
        );
    }
    // JSON, not `==`: a NaN that validation lets through is equal to itself there.
    let as_json = |s: &Scenario| {
        let mut s = s.clone();
        s.text.clear();
        serde_json::to_string(&s).unwrap_or_default()
    };
    assert_eq!(
        as_json(&again),
        as_json(&first),
        "the scenario as run reads back different"
    );
}

/// The WAMIT readers (`.1`, `.3`, `.hst`, `.out`) and the database built from them.
///
/// Input: either one file, given to every reader (`.out` with its database), or the
/// texts of `ROOT.1`, `ROOT.3` and optionally `ROOT.hst` separated by NUL bytes, read
/// together into a database as a file root is.
pub fn wamit(data: &[u8]) {
    let Some(s) = text(data) else { return };
    let root = Path::new("fuzz");
    let mut parts = s.split('\0');
    let (Some(first), second, third) = (parts.next(), parts.next(), parts.next()) else {
        return;
    };
    match second {
        Some(dot3) => {
            if let Ok(data) = wamit::parse_numeric(root, first, dot3, third) {
                database(data);
            }
        }
        None => {
            let _ = wamit::parse_numeric(root, first, first, None);
            let _ = wamit::parse_numeric(root, first, first, Some(first));
            if let Ok(data) = wamit::parse_out(Path::new("fuzz.out"), first) {
                database(data);
            }
        }
    }
}

/// Gives read WAMIT data its dimensions and evaluates it, as a run does.
fn database(data: wamit::WamitData) {
    let Ok(db) = HydroDatabase::from_wamit(data, Dimensions::default(), "fuzz".into()) else {
        return;
    };
    let (lo, hi) = (db.omega_min(), db.omega_max());
    assert!(lo <= hi, "frequency range [{lo}, {hi}] is reversed");
    for dof in [Dof::Surge, Dof::Heave] {
        for omega in [lo, 0.5 * (lo + hi), hi, 2.0 * hi] {
            let _ = db.mode_at(dof, omega);
        }
    }
}

/// The hull mesh reader: the bytes as an OBJ file and as an STL file (ASCII or binary).
/// A hull that loads must enclose a positive, finite volume.
pub fn mesh(data: &[u8]) {
    for name in ["fuzz.obj", "fuzz.stl"] {
        if let Ok(hull) = HullMesh::from_bytes(Path::new(name), data) {
            let v = hull.volume_m3();
            assert!(
                v.is_finite() && v > 0.0,
                "{name}: loaded with volume {v} m³"
            );
        }
    }
}

/// The scenario the URDF entry builds its multibody models for (the study's standard
/// case), prepared once per process; `None` if it does not prepare (then the entry
/// stops at loading).
fn urdf_setup() -> Option<&'static Setup> {
    static SETUP: OnceLock<Option<Setup>> = OnceLock::new();
    SETUP
        .get_or_init(|| {
            let scn = Scenario::load(
                Path::new("builtin:scenarios/thesis/ch3-case2.toml"),
                &["simulation.duration_s=0.01".to_string()],
            )
            .ok()?;
            setup::setup(&scn).ok()
        })
        .as_ref()
}

/// The URDF loader, and the multibody model built from what it loads (two steps of it).
pub fn urdf(data: &[u8]) {
    let Some(s) = text(data) else { return };
    let Ok(mech) = Mechanism::from_str(s, Path::new("fuzz.urdf")) else {
        return;
    };
    let fk = mech.forward_kinematics(|_| 0.1);
    assert_eq!(fk.len(), mech.joints.len(), "one pose per joint");
    let Some(setup) = urdf_setup() else { return };
    let PtoModel::Brmc(brmc) = setup::pto_model(&setup.scenario) else {
        return;
    };
    if let Ok(mut model) =
        multibody::build_with_mechanism(setup, CouplingParams::default(), mech, brmc)
    {
        for _ in 0..2 {
            if Model::step(&mut model).is_err() {
                break;
            }
        }
    }
}
