//! The study's test protocol (MODEL.md §5): the wave cases, the mass test, the
//! tolerances and their reasons, and the keys the protocol sets itself.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::scenario::{self, Scenario};

use super::optimise::SearchOptions;

use super::{Result, ValidationError};

/// One regular-wave case of the tank tests.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveCase {
    /// "case 1", …
    pub name: String,
    /// Its scenario file (chapter 3, M1).
    pub scenario: PathBuf,
    /// Buoy amplitude ÷ wave amplitude the study observed with M1 (fraction).
    pub measured_amplitude_ratio: f64,
    /// The loads R_u the study tried in this case, N·m·s/rad.
    pub loads_tried_n_m_s_rad: Vec<f64>,
    /// The load of those that gave the most energy in the tank, N·m·s/rad.
    pub measured_best_load_n_m_s_rad: f64,
    /// The physical reason believed when the twin's amplitude ratio is above the study's.
    pub reason_if_twin_high: String,
    /// The physical reason believed when it is below.
    pub reason_if_twin_low: String,
}

/// The mass test: one wave, one load, three masses.
#[derive(Debug, Clone, PartialEq)]
pub struct MassTest {
    /// Index into [`Protocol::cases`] of the wave whose frequency is used.
    pub case: usize,
    /// Load R_u, N·m·s/rad.
    pub load_n_m_s_rad: f64,
    /// Wave height, m (see the module documentation for the choice).
    pub height_m: f64,
    /// M1, M2, M3, kg.
    pub masses_kg: Vec<f64>,
    /// Mean generated power with the heaviest mass, W.
    pub measured_generated_power_w: f64,
    /// Estimated absorbed power with the heaviest mass, W.
    pub measured_absorbed_power_w: f64,
    /// ½·P_c, W.
    pub measured_half_available_power_w: f64,
    /// P_g / P_a (fraction).
    pub measured_pto_efficiency: f64,
    /// P_a / P_c (fraction).
    pub measured_capture_width_ratio: f64,
}

/// The tolerances of the observations, each with its reason in [`Protocol::thesis`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Amplitude ratios, absolute (fraction).
    pub amplitude_ratio: f64,
    /// Generated and absorbed power, relative (fraction of the measured value).
    pub power_fraction: f64,
    /// ½·P_c, relative.
    pub half_available_fraction: f64,
    /// Efficiencies and capture width ratio, absolute (fraction).
    pub efficiency: f64,
    /// The relative change of energy from the first to the last tilt, one-sided
    /// (fraction): a change of the wrong sign counts by its size in these units.
    pub tilt_change: f64,
}

/// The test protocol of MODEL.md §5.
#[derive(Debug, Clone, PartialEq)]
pub struct Protocol {
    /// The three regular waves with M1.
    pub cases: Vec<WaveCase>,
    /// The load the amplitude ratios (and so the calibration) are taken at, N·m·s/rad.
    pub amplitude_load_n_m_s_rad: f64,
    /// Length of the study's steady-state records, s.
    pub record_s: f64,
    /// The mass test.
    pub mass: MassTest,
    /// Tolerances.
    pub tolerances: Tolerances,
    /// The parameters `--calibrate` fits, with their admissible bounds.
    pub parameters: Vec<ParameterSpec>,
    /// The parameters held at a fixed value during the calibration.
    pub fixed: Vec<FixedParameter>,
    /// The flywheel inertias of the chapter-3 tests each fit is made under, kg·m².
    pub flywheel_hypotheses: Vec<(String, f64)>,
    /// The search of the best fit (start grid, pattern search).
    pub fit_search: SearchOptions,
    /// The inner search at each point of a profile.
    pub profile_search: SearchOptions,
    /// Values per profile.
    pub profile_points: usize,
    /// Tilts of the tilt trend, degrees.
    pub tilts_deg: Vec<f64>,
    /// Indices into [`Protocol::cases`] of the tilt trend's waves.
    pub tilt_cases: Vec<usize>,
    /// Per tilt case, whether the tank's energy rose with the tilt (else it fell).
    pub tilt_rises: Vec<bool>,
}

/// A parameter of the calibration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ParameterKind {
    /// `buoy.drag_coefficient`.
    DragCoefficient,
    /// `pto.losses.rack_mesh_efficiency` and `pto.losses.gear_mesh_efficiency`, one value.
    MeshEfficiency,
    /// `pto.losses.guide_friction_coefficient`.
    GuideFriction,
    /// `pto.losses.clutch_drag_torque_n_m`.
    ClutchDrag,
    /// `pto.losses.bearing_drag_torque_n_m`.
    BearingDrag,
    /// `pto.flywheel_inertia_kg_m2`.
    FlywheelInertia,
}

impl ParameterKind {
    /// The scenario keys the parameter sets.
    pub fn keys(self) -> &'static [&'static str] {
        match self {
            ParameterKind::DragCoefficient => &["buoy.drag_coefficient"],
            ParameterKind::MeshEfficiency => &[
                "pto.losses.rack_mesh_efficiency",
                "pto.losses.gear_mesh_efficiency",
            ],
            ParameterKind::GuideFriction => &["pto.losses.guide_friction_coefficient"],
            ParameterKind::ClutchDrag => &["pto.losses.clutch_drag_torque_n_m"],
            ParameterKind::BearingDrag => &["pto.losses.bearing_drag_torque_n_m"],
            ParameterKind::FlywheelInertia => &["pto.flywheel_inertia_kg_m2"],
        }
    }
}

/// A fitted parameter: what it is, its bounds and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterSpec {
    /// Which parameter.
    pub kind: ParameterKind,
    /// Its name in the report.
    pub name: String,
    /// Its unit (empty when dimensionless).
    pub unit: String,
    /// The admissible interval.
    pub bounds: [f64; 2],
    /// Why those bounds.
    pub reason: String,
}

/// A parameter held fixed during the calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FixedParameter {
    /// Which parameter.
    pub kind: ParameterKind,
    /// Its name in the report.
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// Its value.
    pub value: f64,
    /// Why that value.
    pub reason: String,
}

/// The folder of the thesis scenarios (built into the binary).
pub fn default_scenario_dir() -> PathBuf {
    PathBuf::from(crate::builtin::THESIS_SCENARIOS)
}

/// Why each tolerance is what it is (shown in the report).
pub const TOLERANCE_BASIS: [(&str, &str); 7] = [
    (
        "amplitude ratio",
        "±10 percentage points: the study gives the ratios to one significant figure (≈ 60 / \
         100 / 80 %), read off time-series plots of the buoy displacement and of a wave gauge \
         in line with the buoy, whose heights vary along a record",
    ),
    (
        "best load",
        "exact, among the loads the study tried in that case",
    ),
    (
        "power",
        "±15 % of the measured value: the wave height enters the power squared and is known \
         to a few percent along a tank record (±3–5 % in H), and the torque signal has \
         disturbances at its peaks (MODEL.md §5)",
    ),
    (
        "available power",
        "±3 %: ½·P_c is computed from H, ω, h and ρ; the height rounded to the millimetre \
         (±0.7 %) and ρ (1000 kg/m³ assumed, 2.5 % below sea water) are its only uncertainty",
    ),
    (
        "efficiency",
        "±10 percentage points: ratios of two of the powers above, each uncertain by ~5–15 %",
    ),
    (
        "tilt trend",
        "the study gives the direction only (case 2 fell, case 3 rose over 0/5/10/15°): the \
         observation passes when the twin's energy moves the same way at every step; in the \
         calibration the relative change from 0 to 15° is a one-sided term, zero on the \
         right side and (change)/1 % on the wrong one, 1 % being the scatter of a 10 s \
         record's energy in a steady regular wave (the height, repeatable to ~0.5 %, enters \
         squared)",
    ),
    (
        "in the calibration",
        "each tolerance is taken as one standard uncertainty of its observation, the \
         observations as independent: χ² = Σ ((twin − measured)/tolerance)², so Δχ² = 1 \
         bounds a one-parameter 68 % interval and exp(−Δχ²/2) is a likelihood ratio",
    ),
];

/// The four fitted parameters and the reasons for their bounds.
fn parameters() -> Vec<ParameterSpec> {
    let p = |kind, name: &str, unit: &str, bounds, reason: &str| ParameterSpec {
        kind,
        name: name.into(),
        unit: unit.into(),
        bounds,
        reason: reason.into(),
    };
    vec![
        p(
            ParameterKind::DragCoefficient,
            "drag coefficient C_d",
            "",
            [0.2, 3.0],
            "oscillating flow past a hemisphere or disk at Keulegan–Carpenter numbers 0.5–3",
        ),
        p(
            ParameterKind::MeshEfficiency,
            "mesh efficiency η (rack and gear)",
            "",
            [0.90, 0.99],
            "spur and rack meshes: 0.98–0.99 ground and lubricated, 0.90–0.95 rough hand-made",
        ),
        p(
            ParameterKind::GuideFriction,
            "guide friction coefficient μ_g",
            "",
            [0.0, 0.30],
            "plain linear bushings 0.05–0.25, dry steel on bronze up to 0.3",
        ),
        p(
            ParameterKind::ClutchDrag,
            "clutch drag torque",
            "N·m",
            [0.0, 0.05],
            "over-running drag of small sprag clutches, catalogue order 0.005–0.05 N·m",
        ),
    ]
}

impl Protocol {
    /// The study's protocol with the thesis scenarios in `dir` (`ch3-case1..3.toml`).
    pub fn thesis(dir: &Path) -> Self {
        let case =
            |n: usize, ratio: f64, loads: &[f64], best: f64, high: &str, low: &str| WaveCase {
                name: format!("case {n}"),
                scenario: dir.join(format!("ch3-case{n}.toml")),
                measured_amplitude_ratio: ratio,
                loads_tried_n_m_s_rad: loads.to_vec(),
                measured_best_load_n_m_s_rad: best,
                reason_if_twin_high: high.to_string(),
                reason_if_twin_low: low.to_string(),
            };
        let heights = "the study's chapter-3 and chapter-5 heights at the same three \
                       frequencies differ by +14 %, −12 % and +3 %, so the tank's heights \
                       are reproducible to about ±10 % at best";
        Protocol {
            cases: vec![
                case(
                    1,
                    0.60,
                    &[0.05, 0.1, 0.125],
                    0.1,
                    "Case 1 has the smallest wave force of the three (H = 0.084 m), so the \
                     losses that do not scale with the motion weigh most here: Coulomb-like \
                     mesh friction and backlash impacts in the hand-made gears, beyond the \
                     shaft friction identified on its own.",
                    "",
                ),
                case(
                    2,
                    1.00,
                    &[0.05, 0.1, 0.2],
                    0.2,
                    "",
                    &format!("Or the wave at the buoy was higher than the nominal one: {heights}."),
                ),
                case(
                    3,
                    0.80,
                    &[0.1, 0.15, 0.2],
                    0.2,
                    &format!(
                        "Far below its heave resonance (ω_n ≈ {{omega_n}} rad/s for M1) a \
                         buoy follows the longest wave most closely, as the twin does (ratio \
                         near 1 without drag); the study's 80 % in its longest wave points at the wave rather \
                         than the buoy: {heights}, and the longest wave is the one a tank's \
                         beach reflects most, so the height at the buoy need not be the \
                         gauge's."
                    ),
                    "",
                ),
            ],
            amplitude_load_n_m_s_rad: 0.1,
            record_s: 10.0,
            mass: MassTest {
                case: 1,
                load_n_m_s_rad: 0.15,
                height_m: 0.150,
                masses_kg: vec![78.0, 178.0, 278.0],
                measured_generated_power_w: 25.0,
                measured_absorbed_power_w: 31.1,
                measured_half_available_power_w: 37.5,
                measured_pto_efficiency: 0.804,
                measured_capture_width_ratio: 0.416,
            },
            tolerances: Tolerances {
                amplitude_ratio: 0.10,
                power_fraction: 0.15,
                half_available_fraction: 0.03,
                efficiency: 0.10,
                tilt_change: 0.01,
            },
            parameters: parameters(),
            fixed: vec![FixedParameter {
                kind: ParameterKind::BearingDrag,
                name: "bearing drag torque".into(),
                unit: "N·m".into(),
                value: 0.01,
                reason: "two sealed ball bearings on the output shaft; not fitted".into(),
            }],
            flywheel_hypotheses: vec![
                ("chapter 3".into(), 0.0175),
                ("chapter 5".into(), 0.175),
            ],
            fit_search: SearchOptions {
                grid_points: 3,
                initial_step: 0.25,
                final_step: 1.0 / 128.0,
                max_evaluations: 400,
            },
            profile_search: SearchOptions {
                grid_points: 1,
                initial_step: 0.125,
                final_step: 1.0 / 32.0,
                max_evaluations: 60,
            },
            profile_points: 9,
            tilts_deg: vec![0.0, 5.0, 10.0, 15.0],
            tilt_cases: vec![1, 2],
            // MODEL.md §5 (4): case 2's energy fell as β rose 0 → 5 → 10 → 15°, case 3's
            // rose.
            tilt_rises: vec![false, true],
        }
    }

    /// All loads tried in any case, ascending, without repeats.
    pub fn all_loads_n_m_s_rad(&self) -> Vec<f64> {
        let mut loads: Vec<f64> = self
            .cases
            .iter()
            .flat_map(|c| c.loads_tried_n_m_s_rad.iter().copied())
            .chain(std::iter::once(self.amplitude_load_n_m_s_rad))
            .collect();
        loads.sort_by(f64::total_cmp);
        loads.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        loads
    }
}

/// Keys the protocol sets itself, with the reason; `--set` of them is refused.
const RESERVED: [(&str, &str); 3] = [
    (
        "pto.load_coefficient",
        "the protocol sets the load R_u of every run (the loads the study tried)",
    ),
    (
        "buoy.mass_kg",
        "the protocol sets the buoy mass (M1 in the wave cases, M1/M2/M3 in the mass test)",
    ),
    (
        "wave",
        "the protocol's waves are the study's (the chapter-3 cases and the mass test's height)",
    ),
];

/// The dotted key of an override `key=value` (trimmed), or `None` without `=`.
fn override_key(text: &str) -> Option<String> {
    text.split_once('=')
        .map(|(k, _)| k.split('.').map(str::trim).collect::<Vec<_>>().join("."))
}

/// Refuses overrides of keys the protocol sets; returns the keys the overrides give.
pub(super) fn check_overrides(overrides: &[String]) -> Result<Vec<String>> {
    let mut given = Vec::new();
    for text in overrides {
        let Some(key) = override_key(text) else {
            continue; // the scenario loader names the malformed override
        };
        for (reserved, reason) in RESERVED {
            if key == reserved || key.starts_with(&format!("{reserved}.")) {
                return Err(ValidationError::ReservedKey {
                    key,
                    reason: reason.to_string(),
                });
            }
        }
        given.push(key);
    }
    Ok(given)
}

/// The height (m) and frequency (rad/s) of a scenario's regular wave; any other wave is
/// refused.
pub(super) fn regular(scn: &Scenario) -> Result<(f64, f64)> {
    match scn.wave {
        scenario::Wave::Regular {
            height_m,
            frequency_rad_s,
        } => Ok((height_m, frequency_rad_s)),
        _ => Err(ValidationError::NotRegular {
            scenario: source_name(scn),
        }),
    }
}

/// The scenario's file, for messages.
pub(super) fn source_name(scn: &Scenario) -> String {
    scn.source
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "<scenario>".into())
}
