//! Validation against the tank tests of the source study (MODEL.md §5): the test
//! protocol, the observations with their tolerances, and the calibration of the one free
//! parameter, the Morison drag coefficient C_d, on the three M1 amplitude ratios.
//!
//! The protocol (the thesis scenarios, [`Protocol::thesis`]):
//! - **Wave cases.** The chapter-3 files `ch3-case1..3.toml` (M1 = 78 kg, I_fl =
//!   0.0175 kg·m²), each run at the union of the loads R_u tried in any case, so that
//!   "case 2 gives the most energy at every R_u" compares the three waves at the same
//!   load. The amplitude ratios are taken at R_u = 0.1 N·m·s/rad, the one load tried in
//!   all three cases (and the load of the scenario files).
//! - **Mass test.** Case 2's frequency, R_u = 0.15 N·m·s/rad, M = 78 / 178 / 278 kg, at
//!   H = 0.150 m: the study's ½·P_c = 37.5 W is what H ≈ 0.151 m gives with ρ = 1000 kg/m³
//!   (0.170 m would give 47.5 W), and 0.150 m is the measured case-2 height of the
//!   chapter-5 re-run of the same rig — a recorded height, not one fitted to the 37.5 W.
//! - **Energy** of a test is that of the study's records: the mean generated power over
//!   the steady-state window (whole wave periods) × 10 s.
//!
//! Calibration: C_d minimises S(C_d) = Σ_cases (ratio_twin − ratio_measured)² over
//! [0, 5] (a coarse scan, then golden-section search in the best bracket). Nothing else
//! is fitted to the observations.
//!
//! Observation convention (`validation.json`): a numeric observation has numbers for
//! `measured`, `twin` and `tolerance` (absolute, in `unit`; ratios and efficiencies in %,
//! powers in W, loads in N·m·s/rad) and passes when |twin − measured| ≤ tolerance; a
//! qualitative one has short strings (or booleans) for `measured` and `twin`, a string
//! criterion for `tolerance`, and passes when they are equal.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::{json, Value};

use crate::run::{self, RunError, RunOutput, Sample, Setup};
use crate::scenario::{self, Scenario, ScenarioError};
use crate::waves::{self, WaveError};

/// Why a validation could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum ValidationError {
    /// A run of the protocol failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A scenario of the protocol (with the overrides) is wrong.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A wave computation is wrong.
    #[error(transparent)]
    Wave(#[from] WaveError),
    /// An override names a key the protocol sets itself.
    #[error("--set {key}: {reason}")]
    ReservedKey {
        /// The key.
        key: String,
        /// Why it cannot be overridden.
        reason: String,
    },
    /// A scenario of the protocol is not a regular wave.
    #[error("{scenario}: the validation protocol needs a regular wave")]
    NotRegular {
        /// The scenario file.
        scenario: String,
    },
    /// A run produced no value for a figure the protocol needs.
    #[error("{run}: the run gave no {figure}")]
    MissingFigure {
        /// Which run.
        run: String,
        /// Which figure.
        figure: String,
    },
}

impl ValidationError {
    /// Whether the error is the user's input (exit code 2).
    pub fn is_bad_input(&self) -> bool {
        match self {
            ValidationError::Run(e) => e.is_bad_input(),
            ValidationError::Scenario(_)
            | ValidationError::Wave(_)
            | ValidationError::ReservedKey { .. }
            | ValidationError::NotRegular { .. } => true,
            ValidationError::MissingFigure { .. } => false,
        }
    }
}

/// Result of a validation step.
pub type Result<T> = std::result::Result<T, ValidationError>;

/// Which model the protocol runs. Adding a model is one variant here and one arm in
/// [`Model::run`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Model {
    /// The study's lumped model ([`run::run_lumped_setup`]).
    Lumped,
}

impl Model {
    /// The model's name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Model::Lumped => "lumped",
        }
    }

    /// Runs a prepared setup with this model.
    pub fn run(self, setup: &Setup) -> std::result::Result<RunOutput, RunError> {
        match self {
            Model::Lumped => run::run_lumped_setup(setup, &mut run::NoObserver),
        }
    }
}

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
    /// Search interval of C_d.
    pub drag_range: [f64; 2],
    /// Points of the coarse scan of C_d before the golden-section search (≥ 3).
    pub drag_scan_points: usize,
    /// Width of the final C_d bracket.
    pub drag_tolerance: f64,
    /// Tolerances.
    pub tolerances: Tolerances,
}

/// The folder of the thesis scenarios in this repository.
pub fn default_scenario_dir() -> PathBuf {
    PathBuf::from(crate::builtin::THESIS_SCENARIOS)
}

/// Why each tolerance is what it is (shown in the report).
pub const TOLERANCE_BASIS: [(&str, &str); 5] = [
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
];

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
            drag_range: [0.0, 20.0],
            drag_scan_points: 21,
            drag_tolerance: 1e-4,
            tolerances: Tolerances {
                amplitude_ratio: 0.10,
                power_fraction: 0.15,
                half_available_fraction: 0.03,
                efficiency: 0.10,
            },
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

/// Refuses overrides of keys the protocol sets; tells whether C_d is given.
fn check_overrides(overrides: &[String]) -> Result<bool> {
    let mut drag_given = false;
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
        if key == "buoy.drag_coefficient" {
            drag_given = true;
        }
    }
    Ok(drag_given)
}

/// A setup with the drag coefficient `c_d` (the force element and the scenario agree).
fn with_drag(setup: &Setup, c_d: f64) -> Setup {
    let mut s = setup.clone();
    s.hydro.set_drag_coefficient(c_d);
    s.scenario.buoy.drag_coefficient = c_d;
    s
}

/// A setup with the load `r_u`.
fn with_load(setup: &Setup, r_u: f64) -> Setup {
    let mut s = setup.clone();
    s.scenario.pto.load_coefficient = r_u;
    s
}

fn regular(scn: &Scenario) -> Result<(f64, f64)> {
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

fn source_name(scn: &Scenario) -> String {
    scn.source
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "<scenario>".into())
}

fn amplitude_ratio(out: &RunOutput, run: &str) -> Result<f64> {
    out.summary
        .amplitude_ratio
        .ok_or_else(|| ValidationError::MissingFigure {
            run: run.to_string(),
            figure: "amplitude ratio".into(),
        })
}

/// The least-squares objective of the calibration: the M1 amplitude ratios of the three
/// wave cases at the protocol's load, as functions of C_d. It holds one prepared setup
/// per case, so evaluating it costs only the runs.
#[derive(Debug, Clone)]
pub struct AmplitudeObjective {
    /// One setup per wave case (M1, the protocol's load, C_d as loaded).
    pub setups: Vec<Setup>,
    /// The measured ratios (fractions), in case order.
    pub measured: Vec<f64>,
    /// The model that runs.
    pub model: Model,
}

impl AmplitudeObjective {
    /// Prepares the three cases of a protocol with the overrides applied.
    pub fn new(protocol: &Protocol, model: Model, overrides: &[String]) -> Result<Self> {
        let mut setups = Vec::with_capacity(protocol.cases.len());
        for case in &protocol.cases {
            let scn = Scenario::load(&case.scenario, overrides)?;
            regular(&scn)?;
            let setup = run::setup(&scn)?;
            setups.push(with_load(&setup, protocol.amplitude_load_n_m_s_rad));
        }
        Ok(Self {
            setups,
            measured: protocol
                .cases
                .iter()
                .map(|c| c.measured_amplitude_ratio)
                .collect(),
            model,
        })
    }

    /// The twin's amplitude ratios (fractions) at drag coefficient `c_d`.
    pub fn ratios(&self, c_d: f64) -> Result<Vec<f64>> {
        self.setups
            .iter()
            .map(|s| {
                let out = self.model.run(&with_drag(s, c_d))?;
                amplitude_ratio(&out, &source_name(&s.scenario))
            })
            .collect()
    }

    /// S(C_d) = Σ (ratio_twin − ratio_measured)², ratios as fractions.
    pub fn residual(&self, c_d: f64) -> Result<f64> {
        Ok(self.evaluate(c_d)?.residual_sum_of_squares)
    }

    /// The ratios and S at `c_d`.
    pub fn evaluate(&self, c_d: f64) -> Result<ScanPoint> {
        let ratios = self.ratios(c_d)?;
        Ok(ScanPoint {
            drag_coefficient: c_d,
            residual_sum_of_squares: ratios
                .iter()
                .zip(&self.measured)
                .map(|(t, m)| (t - m).powi(2))
                .sum(),
            ratios_pct: ratios.iter().map(|r| pct(*r)).collect(),
        })
    }

    /// Minimises [`Self::residual`] on `range`: a scan at `scan_points` equally spaced
    /// values, then golden-section search in the bracket around the best of them until it
    /// is narrower than `tolerance`. Returns the best point evaluated.
    pub fn fit(&self, range: [f64; 2], scan_points: usize, tolerance: f64) -> Result<Fit> {
        let [lo, hi] = range;
        let n = scan_points.max(3);
        let mut evaluations = 0usize;
        let mut eval = |x: f64| -> Result<ScanPoint> {
            evaluations += 1;
            self.evaluate(x)
        };
        let mut scan = Vec::with_capacity(n);
        for i in 0..n {
            let x = lo + (hi - lo) * i as f64 / (n - 1) as f64;
            scan.push(eval(x)?);
        }
        let by_residual = |a: &&ScanPoint, b: &&ScanPoint| {
            a.residual_sum_of_squares
                .total_cmp(&b.residual_sum_of_squares)
        };
        let i = scan
            .iter()
            .enumerate()
            .min_by(|a, b| by_residual(&a.1, &b.1))
            .map_or(0, |(i, _)| i);
        let mut best = scan[i].clone();
        let mut a = scan[i.saturating_sub(1)].drag_coefficient;
        let mut b = scan[(i + 1).min(n - 1)].drag_coefficient;
        let inv_phi = (5f64.sqrt() - 1.0) / 2.0;
        let mut pc = eval(b - inv_phi * (b - a))?;
        let mut pd = eval(a + inv_phi * (b - a))?;
        while b - a > tolerance {
            if pc.residual_sum_of_squares < pd.residual_sum_of_squares {
                b = pd.drag_coefficient;
                pd = pc;
                pc = eval(b - inv_phi * (b - a))?;
            } else {
                a = pc.drag_coefficient;
                pc = pd;
                pd = eval(a + inv_phi * (b - a))?;
            }
        }
        for p in [pc, pd] {
            if p.residual_sum_of_squares < best.residual_sum_of_squares {
                best = p;
            }
        }
        Ok(Fit {
            best,
            evaluations,
            scan,
        })
    }
}

/// The objective at one C_d.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScanPoint {
    /// C_d.
    pub drag_coefficient: f64,
    /// S(C_d).
    pub residual_sum_of_squares: f64,
    /// The twin's ratios (%), in case order.
    pub ratios_pct: Vec<f64>,
}

/// The result of [`AmplitudeObjective::fit`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fit {
    /// C_d* and its residual.
    pub best: ScanPoint,
    /// Objective evaluations (each runs the three cases).
    pub evaluations: usize,
    /// The coarse scan.
    pub scan: Vec<ScanPoint>,
}

/// The calibration as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// The C_d every run of the report used.
    pub drag_coefficient: f64,
    /// `true` when fitted here, `false` when given with `--set buoy.drag_coefficient`.
    pub fitted: bool,
    /// S(C_d) = Σ (ratio_twin − ratio_measured)² over the three M1 cases (fractions²).
    pub residual_sum_of_squares: f64,
    /// √(S/3), percentage points of amplitude ratio.
    pub residual_rms_percentage_points: f64,
    /// The search interval.
    pub range: [f64; 2],
    /// Objective evaluations.
    pub evaluations: usize,
    /// The coarse scan.
    pub scan: Vec<ScanPoint>,
    /// The load of the calibration runs, N·m·s/rad.
    pub load_n_m_s_rad: f64,
    /// Per case: name, measured and twin ratio (%) at C_d.
    pub cases: Vec<CalibrationCase>,
    /// Drag reference areas of the M1 buoy at rest.
    pub drag_area: DragArea,
    /// C_d written in the scenario files (before any override), for comparison.
    pub scenario_files_drag_coefficient: f64,
    /// The objective without drag (C_d = 0), for comparison.
    pub without_drag: ScanPoint,
    /// Whether the fit lies on an end of the search interval.
    pub at_bound: bool,
}

/// A diagnostic run beside the protocol (not an observation): one parameter changed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sensitivity {
    /// What it is.
    pub name: String,
    /// What was changed from the protocol's run.
    pub changed: String,
    /// Its figures.
    pub run: RunRecord,
}

/// One case of the calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationCase {
    /// Case name.
    pub name: String,
    /// Measured ratio, %.
    pub measured_amplitude_ratio_pct: f64,
    /// Twin ratio at C_d, %.
    pub twin_amplitude_ratio_pct: f64,
}

/// How the drag area is defined, with its values for M1.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DragArea {
    /// Heave: the waterplane disk π r_wl² at the rest draft.
    pub heave_m2: f64,
    /// Surge: the submerged circular segment (the cap's silhouette along the waves).
    pub surge_m2: f64,
    /// Draft at rest, m.
    pub draft_m: f64,
    /// The definition in words.
    pub definition: String,
}

/// Why C_d is searched on [0, 20] (shown in the report).
pub const DRAG_RANGE_REASON: &str =
    "The interval is [0, 20] rather than the [0, 5] first planned: on [0, 5] S falls all the \
     way to 5, so a fit there would only return the bound; 20 lies well past the minimum \
     (the scan below rises again beyond it)";

/// The drag-area definition, as the report states it.
pub const DRAG_AREA_DEFINITION: &str =
    "F_v = −½ ρ C_d A v|v| per mode on the buoy's own velocity (MODEL.md 3.10–3.11; \
     twin/src/hydro/force.rs): heave A_3 = π r_wl², the waterplane disk at the rest draft \
     (r_wl² = 2 a d − d²); surge A_1 = the submerged circular segment of the hemisphere \
     (its silhouette seen along the waves); both fixed at the rest draft; one C_d for both";

/// One run of the protocol, as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRecord {
    /// `load` (wave cases) or `mass`.
    pub test: String,
    /// Case name.
    pub case: String,
    /// Buoy mass, kg.
    pub mass_kg: f64,
    /// Wave height, m.
    pub height_m: f64,
    /// Wave frequency, rad/s.
    pub frequency_rad_s: f64,
    /// R_u, N·m·s/rad.
    pub load_n_m_s_rad: f64,
    /// Buoy amplitude, m.
    pub buoy_amplitude_m: f64,
    /// Buoy ÷ wave amplitude, %.
    pub amplitude_ratio_pct: f64,
    /// Energy of a record: mean generated power × record length, J.
    pub record_energy_j: f64,
    /// Mean generated power, W.
    pub mean_generated_power_w: f64,
    /// Mean absorbed power, W.
    pub mean_absorbed_power_w: f64,
    /// P_c, W.
    pub available_power_w: f64,
    /// P_g / P_a, %.
    pub pto_efficiency_pct: Option<f64>,
    /// P_a / P_c, %.
    pub capture_width_ratio_pct: Option<f64>,
}

/// One observation of MODEL.md §5 against the twin.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Observation {
    /// What is observed.
    pub name: String,
    /// The study's value: a number, or a short string / bool for a qualitative one.
    pub measured: Value,
    /// The twin's value, of the same kind.
    pub twin: Value,
    /// twin − measured, for numbers.
    pub difference: Option<f64>,
    /// Absolute tolerance in `unit` for numbers; the criterion for qualitative ones.
    pub tolerance: Value,
    /// Whether the twin agrees within the tolerance.
    pub pass: bool,
    /// Unit of the numbers (`%`, `W`, `N·m·s/rad`), empty for qualitative ones.
    pub unit: String,
    /// The twin's detail behind its value.
    pub note: String,
    /// Where the twin disagrees: the physical reason believed. Empty when it agrees.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub cause: String,
}

impl Observation {
    fn numeric(name: &str, unit: &str, measured: f64, twin: f64, tolerance: f64) -> Self {
        let difference = twin - measured;
        Observation {
            name: name.to_string(),
            measured: json!(measured),
            twin: json!(twin),
            difference: Some(difference),
            tolerance: json!(tolerance),
            pass: difference.abs() <= tolerance * (1.0 + 1e-12),
            unit: unit.to_string(),
            note: String::new(),
            cause: String::new(),
        }
    }

    fn qualitative(name: &str, measured: Value, twin: Value, criterion: &str) -> Self {
        Observation {
            name: name.to_string(),
            pass: measured == twin,
            measured,
            twin,
            difference: None,
            tolerance: json!(criterion),
            unit: String::new(),
            note: String::new(),
            cause: String::new(),
        }
    }

    fn note(mut self, note: String) -> Self {
        self.note = note;
        self
    }

    /// Attaches `cause` when the observation fails.
    fn cause_if_off(mut self, cause: &str) -> Self {
        let cause = cause.trim();
        if !self.pass {
            self.cause = cause.to_string();
        }
        self
    }

    /// How far the twin is from the study in tolerances (|difference| / tolerance); 1 for
    /// a failed exact or qualitative observation, 0 for a passed one of those.
    pub fn severity(&self) -> f64 {
        match (self.difference, self.tolerance.as_f64()) {
            (Some(d), Some(t)) if t > 0.0 => d.abs() / t,
            _ if self.pass => 0.0,
            _ => 1.0,
        }
    }
}

/// A plotted record: the last [`Protocol::record_s`] of a run, time from 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// Legend, e.g. "R_u = 0.1".
    pub label: String,
    /// Time from the start of the record, s.
    pub time_s: Vec<f64>,
    /// Wave elevation at the buoy, m.
    pub wave_elevation_m: Vec<f64>,
    /// Buoy displacement along the shaft, m.
    pub displacement_m: Vec<f64>,
    /// Generated energy since the start of the record, J.
    pub generated_energy_j: Vec<f64>,
}

impl Trace {
    fn from_samples(label: String, samples: &[Sample], record_s: f64) -> Self {
        let end = samples.last().map_or(0.0, |s| s.time_s);
        let start = (end - record_s).max(0.0);
        let rec: Vec<&Sample> = samples
            .iter()
            .filter(|s| s.time_s >= start - 1e-9)
            .collect();
        let t0 = rec.first().map_or(0.0, |s| s.time_s);
        let e0 = rec.first().map_or(0.0, |s| s.generated_energy_j);
        Trace {
            label,
            time_s: rec.iter().map(|s| s.time_s - t0).collect(),
            wave_elevation_m: rec.iter().map(|s| s.wave_elevation_m).collect(),
            displacement_m: rec.iter().map(|s| s.buoy_position_m).collect(),
            generated_energy_j: rec.iter().map(|s| s.generated_energy_j - e0).collect(),
        }
    }
}

/// The traces of one panel (one wave case, or the mass test).
#[derive(Debug, Clone, PartialEq)]
pub struct TraceGroup {
    /// Panel title.
    pub title: String,
    /// Its traces.
    pub traces: Vec<Trace>,
}

/// ½·P_c at one wave height (the mass test's height check).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HeightCheck {
    /// Wave height, m.
    pub height_m: f64,
    /// ½·P_c = ½ · ρ g H²/8 · c_g · 2a, W.
    pub half_available_power_w: f64,
}

/// The mass test's wave and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MassTestRecord {
    /// The height used, m.
    pub height_m: f64,
    /// The frequency (case 2), rad/s.
    pub frequency_rad_s: f64,
    /// The load, N·m·s/rad.
    pub load_n_m_s_rad: f64,
    /// ½·P_c at candidate heights.
    pub height_check: Vec<HeightCheck>,
    /// The height that gives the study's ½·P_c exactly, m.
    pub height_for_measured_half_available_m: f64,
    /// The height that gives P_c = P_a / η_a (31.1 W / 41.6 %), m.
    pub height_for_measured_capture_width_m: f64,
    /// Why this height.
    pub reason: String,
}

/// The validation report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// C_d of every run.
    pub drag_coefficient: f64,
    /// Observations of MODEL.md §5.
    pub observations: Vec<Observation>,
    /// The model.
    pub model: String,
    /// The calibration.
    pub calibration: Calibration,
    /// The mass test's wave.
    pub mass_test: MassTestRecord,
    /// Every run of the protocol.
    pub runs: Vec<RunRecord>,
    /// Record length of energies and plots, s.
    pub record_s: f64,
    /// Tolerances and their reasons.
    pub tolerance_basis: Vec<[String; 2]>,
    /// Diagnostic runs behind the explanations of the disagreements.
    pub sensitivity: Vec<Sensitivity>,
    /// Displacement/energy records per wave case, at the loads tried (for plots).
    #[serde(skip)]
    pub case_traces: Vec<TraceGroup>,
    /// Records of the mass test (for plots).
    #[serde(skip)]
    pub mass_traces: TraceGroup,
}

impl Report {
    /// `validation.json`: `{"drag_coefficient", "observations": [{"name", "measured",
    /// "twin", "tolerance", "pass", …}], …}`.
    pub fn to_json(&self) -> Value {
        serde_json::to_value(self).unwrap_or(Value::Null)
    }

    /// Number of observations that pass.
    pub fn passed(&self) -> usize {
        self.observations.iter().filter(|o| o.pass).count()
    }
}

fn pct(x: f64) -> f64 {
    100.0 * x
}

fn record_of(
    test: &str,
    case: &str,
    setup: &Setup,
    out: &RunOutput,
    record_s: f64,
) -> Result<RunRecord> {
    let scn = &setup.scenario;
    let (height_m, frequency_rad_s) = regular(scn)?;
    let s = &out.summary;
    Ok(RunRecord {
        test: test.into(),
        case: case.into(),
        mass_kg: scn.buoy.mass_kg,
        height_m,
        frequency_rad_s,
        load_n_m_s_rad: scn.pto.load_coefficient,
        buoy_amplitude_m: s.buoy_amplitude_m,
        amplitude_ratio_pct: pct(amplitude_ratio(out, case)?),
        record_energy_j: s.mean_generated_power_w * record_s,
        mean_generated_power_w: s.mean_generated_power_w,
        mean_absorbed_power_w: s.mean_absorbed_power_w,
        available_power_w: s.available_power_w,
        pto_efficiency_pct: s.pto_efficiency.map(pct),
        capture_width_ratio_pct: s.capture_width_ratio.map(pct),
    })
}

fn load_label(r_u: f64) -> String {
    format!("R_u = {r_u}")
}

fn same_load(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// ½·P_c of a regular wave for a buoy of `radius_m`.
fn half_available_w(scn: &Scenario, height_m: f64, omega_rad_s: f64) -> Result<f64> {
    let p_w = waves::regular_energy_flux_w_per_m(
        height_m,
        omega_rad_s,
        scn.water.depth_m.metres(),
        scn.water.density_kg_m3,
        scn.water.gravity_m_s2,
    )?;
    Ok(0.5 * p_w * 2.0 * scn.buoy.radius_m)
}

/// The wave cases run at every load of the protocol.
struct LoadSweep {
    loads: Vec<f64>,
    /// energy[case][load], J per record.
    energy: Vec<Vec<f64>>,
    /// amplitude[case][load], m.
    amplitude: Vec<Vec<f64>>,
    /// Ratio (fraction) per case at the protocol's amplitude load.
    ratio: Vec<f64>,
    runs: Vec<RunRecord>,
    traces: Vec<TraceGroup>,
}

impl LoadSweep {
    fn index(&self, r_u: f64) -> Option<usize> {
        self.loads.iter().position(|&l| same_load(l, r_u))
    }
}

fn load_sweep(protocol: &Protocol, model: Model, setups: &[Setup], c_d: f64) -> Result<LoadSweep> {
    let loads = protocol.all_loads_n_m_s_rad();
    let mut sweep = LoadSweep {
        loads: loads.clone(),
        energy: Vec::new(),
        amplitude: Vec::new(),
        ratio: Vec::new(),
        runs: Vec::new(),
        traces: Vec::new(),
    };
    for (case, setup) in protocol.cases.iter().zip(setups) {
        let base = with_drag(setup, c_d);
        let (h, w) = regular(&base.scenario)?;
        let mut group = TraceGroup {
            title: format!(
                "{}: H = {h} m, ω = {w} rad/s, M = {} kg, C_d = {c_d:.3}",
                case.name, base.scenario.buoy.mass_kg
            ),
            traces: Vec::new(),
        };
        let (mut e_row, mut a_row, mut ratio) = (Vec::new(), Vec::new(), f64::NAN);
        for &r_u in &loads {
            let s = with_load(&base, r_u);
            let out = model.run(&s)?;
            let rec = record_of("load", &case.name, &s, &out, protocol.record_s)?;
            if same_load(r_u, protocol.amplitude_load_n_m_s_rad) {
                ratio = rec.amplitude_ratio_pct / 100.0;
            }
            if case
                .loads_tried_n_m_s_rad
                .iter()
                .any(|&l| same_load(l, r_u))
            {
                group.traces.push(Trace::from_samples(
                    load_label(r_u),
                    &out.samples,
                    protocol.record_s,
                ));
            }
            e_row.push(rec.record_energy_j);
            a_row.push(rec.buoy_amplitude_m);
            sweep.runs.push(rec);
        }
        sweep.ratio.push(ratio);
        sweep.energy.push(e_row);
        sweep.amplitude.push(a_row);
        sweep.traces.push(group);
    }
    Ok(sweep)
}

/// The mass test's runs.
struct MassOutcome {
    /// ("M1", record), …
    records: Vec<(String, RunRecord)>,
    traces: TraceGroup,
    /// The heaviest buoy's setup (with C_d), for the diagnostic runs.
    heaviest: Option<Setup>,
    height_m: f64,
    frequency_rad_s: f64,
}

fn mass_runs(
    protocol: &Protocol,
    model: Model,
    overrides: &[String],
    c_d: f64,
    case: &WaveCase,
) -> Result<MassOutcome> {
    let mt = &protocol.mass;
    let mut outcome = MassOutcome {
        records: Vec::new(),
        traces: TraceGroup {
            title: String::new(),
            traces: Vec::new(),
        },
        heaviest: None,
        height_m: mt.height_m,
        frequency_rad_s: f64::NAN,
    };
    for (mi, &m) in mt.masses_kg.iter().enumerate() {
        let mut sets = overrides.to_vec();
        sets.push(format!("buoy.mass_kg={m:?}"));
        sets.push(format!("wave.height_m={:?}", mt.height_m));
        sets.push(format!("pto.load_coefficient={:?}", mt.load_n_m_s_rad));
        let scn = Scenario::load(&case.scenario, &sets)?;
        (outcome.height_m, outcome.frequency_rad_s) = regular(&scn)?;
        let setup = with_drag(&run::setup(&scn)?, c_d);
        let out = model.run(&setup)?;
        let name = format!("M{}", mi + 1);
        let rec = record_of("mass", &case.name, &setup, &out, protocol.record_s)?;
        outcome.traces.traces.push(Trace::from_samples(
            format!("{name} = {m} kg"),
            &out.samples,
            protocol.record_s,
        ));
        outcome.records.push((name, rec));
        outcome.heaviest = Some(setup);
    }
    outcome.traces.title = format!(
        "mass test: {}, H = {} m, ω = {} rad/s, R_u = {}, C_d = {c_d:.3}",
        case.name, outcome.height_m, outcome.frequency_rad_s, mt.load_n_m_s_rad
    );
    Ok(outcome)
}

/// Chapter 5's flywheel inertia (MODEL.md §4), for the mass test's diagnostic run.
pub const CHAPTER5_FLYWHEEL_KG_M2: f64 = 0.175;

/// Runs the whole protocol with `model`, the overrides applied to every scenario.
/// C_d is fitted unless the overrides give `buoy.drag_coefficient`.
pub fn validate(protocol: &Protocol, model: Model, overrides: &[String]) -> Result<Report> {
    let drag_given = check_overrides(overrides)?;
    let files_drag = match protocol.cases.first() {
        Some(c) => Scenario::load(&c.scenario, &[])?.buoy.drag_coefficient,
        None => 0.0,
    };
    let objective = AmplitudeObjective::new(protocol, model, overrides)?;

    // --- Calibration -------------------------------------------------------------------
    let fit = if drag_given {
        let c = objective
            .setups
            .first()
            .map_or(0.0, |s| s.scenario.buoy.drag_coefficient);
        Fit {
            best: objective.evaluate(c)?,
            evaluations: 1,
            scan: Vec::new(),
        }
    } else {
        objective.fit(
            protocol.drag_range,
            protocol.drag_scan_points,
            protocol.drag_tolerance,
        )?
    };
    let c_d = fit.best.drag_coefficient;
    let without_drag = match fit.scan.first() {
        Some(p) if p.drag_coefficient == 0.0 => p.clone(),
        _ => objective.evaluate(0.0)?,
    };
    let [lo, hi] = protocol.drag_range;
    let at_bound = !drag_given
        && ((c_d - lo).abs() <= protocol.drag_tolerance
            || (hi - c_d).abs() <= protocol.drag_tolerance);
    let drag_area = match objective.setups.first() {
        Some(s) => DragArea {
            heave_m2: s.hydro.drag_area_m2[1],
            surge_m2: s.hydro.drag_area_m2[0],
            draft_m: s.hydro.draft_m,
            definition: DRAG_AREA_DEFINITION.into(),
        },
        None => DragArea {
            heave_m2: 0.0,
            surge_m2: 0.0,
            draft_m: 0.0,
            definition: DRAG_AREA_DEFINITION.into(),
        },
    };

    // --- Runs ---------------------------------------------------------------------------
    let sweep = load_sweep(protocol, model, &objective.setups, c_d)?;
    let mt = &protocol.mass;
    let mass_case = protocol
        .cases
        .get(mt.case)
        .ok_or_else(|| ValidationError::MissingFigure {
            run: "mass test".into(),
            figure: format!("wave case {}", mt.case + 1),
        })?;
    let mass = mass_runs(protocol, model, overrides, c_d, mass_case)?;

    // Diagnostics behind the explanations: the heaviest buoy without drag, and with
    // chapter 5's flywheel.
    let mut sensitivity = Vec::new();
    if let Some(heavy) = &mass.heaviest {
        let name = |what: &str| format!("M3 = {} kg, {what}", heavy.scenario.buoy.mass_kg);
        let s0 = with_drag(heavy, 0.0);
        let out = model.run(&s0)?;
        sensitivity.push(Sensitivity {
            name: name("without drag"),
            changed: format!("C_d = 0 instead of {c_d:.3}"),
            run: record_of("mass", &mass_case.name, &s0, &out, protocol.record_s)?,
        });
        let mut sf = heavy.clone();
        sf.scenario.pto.flywheel_inertia_kg_m2 = CHAPTER5_FLYWHEEL_KG_M2;
        let out = model.run(&sf)?;
        sensitivity.push(Sensitivity {
            name: name("chapter 5's flywheel"),
            changed: format!(
                "I_fl = {CHAPTER5_FLYWHEEL_KG_M2} kg·m² instead of {} kg·m²",
                heavy.scenario.pto.flywheel_inertia_kg_m2
            ),
            run: record_of("mass", &mass_case.name, &sf, &out, protocol.record_s)?,
        });
        let sb = with_drag(&sf, 0.0);
        let out = model.run(&sb)?;
        sensitivity.push(Sensitivity {
            name: name("chapter 5's flywheel, without drag"),
            changed: "both of the above".into(),
            run: record_of("mass", &mass_case.name, &sb, &out, protocol.record_s)?,
        });
    }

    // --- Observations --------------------------------------------------------------------
    let tol = protocol.tolerances;
    let mut observations = Vec::new();
    for (ci, case) in protocol.cases.iter().enumerate() {
        let ratio = sweep.ratio[ci];
        let r0 = without_drag.ratios_pct.get(ci).copied().unwrap_or(f64::NAN);
        let omega_n = objective.setups.get(ci).map_or(f64::NAN, |s| {
            let m = s.scenario.buoy.mass_kg + s.hydro.added_mass_kg()[1];
            (s.hydro.heave_stiffness_n_m / m).sqrt()
        });
        let o = Observation::numeric(
            &format!(
                "M1 amplitude ratio, {} (R_u = {})",
                case.name, protocol.amplitude_load_n_m_s_rad
            ),
            "%",
            pct(case.measured_amplitude_ratio),
            pct(ratio),
            pct(tol.amplitude_ratio),
        )
        .note(format!(
            "calibration target; C_d = {c_d:.3}; without drag {r0:.1} %; undamped heave \
             natural frequency √(C33/(M + A33(∞))) = {omega_n:.2} rad/s"
        ));
        let cause = if ratio > case.measured_amplitude_ratio {
            format!(
                "No C_d brings the three ratios within tolerance together: quadratic drag acts \
                 most where the buoy is fastest, case 2, which needs it least, so the fit is a \
                 compromise (without drag the twin gives {r0:.0} % here). {}",
                case.reason_if_twin_high
                    .replace("{omega_n}", &format!("{omega_n:.1}"))
            )
        } else {
            format!(
                "The fit's compromise: without drag the twin gives {r0:.0} % here; the drag \
                 that the other cases ask for acts most in this case, where the buoy is \
                 fastest. {}",
                case.reason_if_twin_low
            )
        };
        observations.push(o.cause_if_off(cause.trim()));
    }
    for (ci, case) in protocol.cases.iter().enumerate() {
        let mut tried = case.loads_tried_n_m_s_rad.clone();
        tried.sort_by(f64::total_cmp);
        let amps: Vec<f64> = tried
            .iter()
            .filter_map(|&l| sweep.index(l).map(|i| sweep.amplitude[ci][i]))
            .collect();
        let falls = amps.windows(2).all(|p| p[1] < p[0]);
        let detail = tried
            .iter()
            .zip(&amps)
            .map(|(l, a)| format!("{:.1} mm at R_u = {l}", a * 1000.0))
            .collect::<Vec<_>>()
            .join(", ");
        let word = |b: bool| {
            if b {
                "falls monotonically"
            } else {
                "does not fall monotonically"
            }
        };
        observations.push(
            Observation::qualitative(
                &format!("buoy amplitude vs R_u, {}", case.name),
                json!(word(true)),
                json!(word(falls)),
                "same (strictly decreasing over the loads tried)",
            )
            .note(detail)
            .cause_if_off(
                "At these light loads the brake force is small beside the shaft friction, so \
                 the amplitude is set by the hydrodynamics and the clutch engagement pattern \
                 more than by the load.",
            ),
        );
    }
    let case2 = mt.case;
    let mut losers = Vec::new();
    for (li, &r_u) in sweep.loads.iter().enumerate() {
        let best = (0..sweep.energy.len())
            .max_by(|&a, &b| sweep.energy[a][li].total_cmp(&sweep.energy[b][li]))
            .unwrap_or(0);
        if best != case2 {
            losers.push(format!(
                "R_u = {r_u}: {} gives more ({:.1} J vs {:.1} J)",
                protocol.cases.get(best).map_or("?", |c| c.name.as_str()),
                sweep.energy[best][li],
                sweep.energy.get(case2).map_or(f64::NAN, |r| r[li])
            ));
        }
    }
    let energies_note = sweep
        .loads
        .iter()
        .enumerate()
        .map(|(li, r_u)| {
            let row = sweep
                .energy
                .iter()
                .map(|r| format!("{:.1}", r[li]))
                .collect::<Vec<_>>()
                .join(" / ");
            format!("R_u = {r_u}: {row} J")
        })
        .collect::<Vec<_>>()
        .join("; ");
    observations.push(
        Observation::qualitative(
            &format!("{} gives the most energy at every R_u", mass_case.name),
            json!(true),
            json!(losers.is_empty()),
            "same (every load tried in any case, each case run at each)",
        )
        .note(if losers.is_empty() {
            format!(
                "energy per {} s record, case 1 / 2 / 3: {energies_note}",
                protocol.record_s
            )
        } else {
            losers.join("; ")
        })
        .cause_if_off(
            "The incident power ρ g H² c_g d / 8 is highest in case 2 by far; a different \
             ranking points at the heights or at the clutch model.",
        ),
    );
    for (ci, case) in protocol.cases.iter().enumerate() {
        let tried: Vec<(f64, f64)> = case
            .loads_tried_n_m_s_rad
            .iter()
            .filter_map(|&l| sweep.index(l).map(|i| (l, sweep.energy[ci][i])))
            .collect();
        let (best_load, best_energy) = tried
            .iter()
            .copied()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((f64::NAN, f64::NAN));
        let measured_best_energy = tried
            .iter()
            .find(|(l, _)| same_load(*l, case.measured_best_load_n_m_s_rad))
            .map_or(f64::NAN, |p| p.1);
        let margin = 100.0 * (best_energy / measured_best_energy - 1.0);
        let detail = tried
            .iter()
            .map(|(l, e)| format!("{e:.1} J at R_u = {l}"))
            .collect::<Vec<_>>()
            .join(", ");
        let cause = if best_load > case.measured_best_load_n_m_s_rad {
            format!(
                "In the twin R_u = {best_load} gives only {margin:.1} % more than the study's \
                 best, R_u = {}. Losses that grow with the transmitted torque — mesh friction \
                 and bearing loads in the hand-made gears, which the model lacks (its shaft \
                 friction does not depend on the load) — penalise the heavier load on the rig \
                 and move its optimum down.",
                case.measured_best_load_n_m_s_rad
            )
        } else {
            format!(
                "In the twin R_u = {best_load} gives {margin:.1} % more than the study's best, \
                 R_u = {}: the twin's buoy stalls sooner under a heavy load; the rig's wave \
                 at the buoy may have been larger than nominal.",
                case.measured_best_load_n_m_s_rad
            )
        };
        observations.push(
            Observation::numeric(
                &format!("best R_u among those tried, {}", case.name),
                "N·m·s/rad",
                case.measured_best_load_n_m_s_rad,
                best_load,
                0.0,
            )
            .note(detail)
            .cause_if_off(&cause),
        );
    }

    // Mass test.
    let mut order: Vec<&(String, RunRecord)> = mass.records.iter().collect();
    order.sort_by(|a, b| b.1.record_energy_j.total_cmp(&a.1.record_energy_j));
    let twin_order = order
        .iter()
        .map(|(n, _)| n.as_str())
        .collect::<Vec<_>>()
        .join(" > ");
    let measured_order = (1..=mt.masses_kg.len())
        .rev()
        .map(|i| format!("M{i}"))
        .collect::<Vec<_>>()
        .join(" > ");
    observations.push(
        Observation::qualitative(
            &format!(
                "energy with mass, {} (R_u = {})",
                mass_case.name, mt.load_n_m_s_rad
            ),
            json!(measured_order),
            json!(twin_order),
            "same order",
        )
        .note(
            mass.records
                .iter()
                .map(|(n, r)| format!("{n} ({} kg): {:.1} J", r.mass_kg, r.record_energy_j))
                .collect::<Vec<_>>()
                .join(", "),
        )
        .cause_if_off(
            "A heavier buoy's heave resonance comes down towards the wave's frequency, but the \
             added inertia also raises the force needed to keep the clutches engaged; a \
             different order points at the flywheel inertia of that test.",
        ),
    );
    let sens = |i: usize| sensitivity.get(i).map(|s: &Sensitivity| s.run.clone());
    let reflected_kg = mass.heaviest.as_ref().map_or(f64::NAN, |s| {
        let ratio = s.scenario.pto.gear_ratio / s.scenario.pto.pinion_radius_m;
        CHAPTER5_FLYWHEEL_KG_M2 * ratio * ratio
    });
    let (no_drag, big_flywheel, both) = (sens(0), sens(1), sens(2));
    if let Some((_, m3)) = mass.records.last() {
        let m3_name = format!("M3 = {} kg", m3.mass_kg);
        let g0 = no_drag
            .as_ref()
            .map_or(f64::NAN, |r| r.mean_generated_power_w);
        let gf = big_flywheel
            .as_ref()
            .map_or(f64::NAN, |r| r.mean_generated_power_w);
        let af = big_flywheel
            .as_ref()
            .map_or(f64::NAN, |r| r.mean_absorbed_power_w);
        let gb = both.as_ref().map_or(f64::NAN, |r| r.mean_generated_power_w);
        let e0 = no_drag
            .as_ref()
            .and_then(|r| r.pto_efficiency_pct)
            .unwrap_or(f64::NAN);
        observations.push(
            Observation::numeric(
                &format!("generated power, {m3_name}"),
                "W",
                mt.measured_generated_power_w,
                m3.mean_generated_power_w,
                tol.power_fraction * mt.measured_generated_power_w,
            )
            .note("mean T_u·θ̇ over the steady-state window (whole wave periods)".into())
            .cause_if_off(
                &if m3.mean_generated_power_w < mt.measured_generated_power_w {
                    format!(
                        "Two effects, both run here (see Sensitivity): the drag fitted to \
                         the M1 amplitudes dissipates power that the rig's PTO efficiency \
                         says was not lost that way (without drag the twin generates \
                         {g0:.1} W); and the flywheel — this test's height is the chapter-5 \
                         rig's, and with that rig's flywheel (I_fl = \
                         {CHAPTER5_FLYWHEEL_KG_M2} kg·m², reflected at the rack as \
                         {reflected_kg:.0} kg while a clutch is engaged, which lowers the \
                         buoy's natural frequency towards the wave's) the twin generates \
                         {gf:.1} W; with both, {gb:.1} W. The study does not say which \
                         flywheel this test had."
                    )
                } else {
                    "The rig's drivetrain loses energy the model does not carry (backlash impacts \
                 at every reversal, the torque disturbances at the peaks, MODEL.md §5)."
                        .to_string()
                },
            ),
        );
        observations.push(
            Observation::numeric(
                &format!("absorbed power, {m3_name}"),
                "W",
                mt.measured_absorbed_power_w,
                m3.mean_absorbed_power_w,
                tol.power_fraction * mt.measured_absorbed_power_w,
            )
            .note(
                "twin: excitation work − radiated energy per second (3.24 in the time domain); \
                 study: 3.24 estimated from the measured motion"
                    .into(),
            )
            .cause_if_off(&if m3.mean_absorbed_power_w < mt.measured_absorbed_power_w {
                format!(
                    "The study's 31.1 W is 3.24 evaluated on its measured motion with its BEM \
                     coefficients — an estimate, not a measurement; the twin's M3 moves {:.0} % \
                     of the wave amplitude. With chapter 5's flywheel the twin absorbs {af:.1} W.",
                    m3.amplitude_ratio_pct
                )
            } else {
                "The study's figure is an estimate from 3.24 on the measured motion; the twin's \
                 buoy moves more than the rig's did."
                    .to_string()
            }),
        );
        let half_pc = 0.5 * m3.available_power_w;
        observations.push(
            Observation::numeric(
                "available power ½·P_c",
                "W",
                mt.measured_half_available_power_w,
                half_pc,
                tol.half_available_fraction * mt.measured_half_available_power_w,
            )
            .note(format!(
                "H = {} m at ω = {} rad/s, d = 2a (see the mass test's wave height)",
                mass.height_m, mass.frequency_rad_s
            ))
            .cause_if_off(
                "The study's ½·P_c corresponds to another height or density than the twin's \
                 (see the height check).",
            ),
        );
        let missing = |what: &str| ValidationError::MissingFigure {
            run: m3_name.clone(),
            figure: what.into(),
        };
        let eta_pto = m3
            .pto_efficiency_pct
            .ok_or_else(|| missing("PTO efficiency"))?;
        observations.push(
            Observation::numeric(
                &format!("PTO efficiency P_g/P_a, {m3_name}"),
                "%",
                pct(mt.measured_pto_efficiency),
                eta_pto,
                pct(tol.efficiency),
            )
            .note("friction (and in the twin drag) included".into())
            .cause_if_off(&if eta_pto < pct(mt.measured_pto_efficiency) {
                format!(
                    "In the twin P_a − P_g is shaft friction plus drag, and the drag fitted to \
                     the M1 amplitudes takes its share of P_a before the PTO (without drag \
                     η_pto = {e0:.1} %). The measured 80.4 % leaves at most a fifth of P_a for \
                     friction and drag together, so the damping missing from the amplitude \
                     ratios is probably not viscous drag on the buoy."
                )
            } else {
                "The twin's drivetrain has no backlash, mesh losses or bearing drag beyond the \
                 identified shaft friction."
                    .to_string()
            }),
        );
        let cwr = m3
            .capture_width_ratio_pct
            .ok_or_else(|| missing("capture width ratio"))?;
        observations.push(
            Observation::numeric(
                &format!("capture width ratio P_a/P_c, {m3_name}"),
                "%",
                pct(mt.measured_capture_width_ratio),
                cwr,
                pct(tol.efficiency),
            )
            .note(format!("P_c = {:.2} W", m3.available_power_w))
            .cause_if_off("It follows the absorbed power (P_c is the same in both): see there."),
        );
    }

    // --- Height check of the mass test ---------------------------------------------------
    let case_scn = &objective
        .setups
        .get(mt.case)
        .ok_or_else(|| ValidationError::MissingFigure {
            run: "mass test".into(),
            figure: "scenario".into(),
        })?
        .scenario;
    let (h_case, w_case) = regular(case_scn)?;
    let unit = half_available_w(case_scn, 1.0, w_case)?; // ½P_c per m² of H²
    let h_half = (mt.measured_half_available_power_w / unit).sqrt();
    let p_c_from_cwr = mt.measured_absorbed_power_w / mt.measured_capture_width_ratio;
    let h_cwr = (0.5 * p_c_from_cwr / unit).sqrt();
    let mut heights = vec![h_case, mt.height_m, h_half];
    heights.sort_by(f64::total_cmp);
    heights.dedup();
    let mass_test = MassTestRecord {
        height_m: mass.height_m,
        frequency_rad_s: mass.frequency_rad_s,
        load_n_m_s_rad: mt.load_n_m_s_rad,
        height_check: heights
            .into_iter()
            .map(|h| HeightCheck {
                height_m: h,
                half_available_power_w: unit * h * h,
            })
            .collect(),
        height_for_measured_half_available_m: h_half,
        height_for_measured_capture_width_m: h_cwr,
        reason: format!(
            "½·P_c = {:.1} W (MODEL.md §5) needs H = {h_half:.4} m at ω = {w_case} rad/s with \
             ρ = {} kg/m³, and P_c = P_a/η_a = {p_c_from_cwr:.1} W needs H = {h_cwr:.4} m; the \
             chapter-3 case-2 height {h_case} m would give {:.1} W, {:.0} % more, so the mass \
             test was not run at it. The twin uses H = {} m, the case-2 height the study \
             measured in its chapter-5 re-run of the rig: a recorded height rather than one \
             fitted to the 37.5 W, and within 1 % of both inversions. The test keeps \
             chapter 3's flywheel (I_fl = {} kg·m²); chapter 5's is run as a sensitivity",
            mt.measured_half_available_power_w,
            case_scn.water.density_kg_m3,
            unit * h_case * h_case,
            100.0 * (unit * h_case * h_case / mt.measured_half_available_power_w - 1.0),
            mt.height_m,
            case_scn.pto.flywheel_inertia_kg_m2,
        ),
    };

    let mut runs = sweep.runs;
    runs.extend(mass.records.into_iter().map(|(_, r)| r));
    let n_cases = protocol.cases.len().max(1) as f64;
    let s_min = fit.best.residual_sum_of_squares;
    Ok(Report {
        drag_coefficient: c_d,
        observations,
        model: model.name().into(),
        calibration: Calibration {
            drag_coefficient: c_d,
            fitted: !drag_given,
            residual_sum_of_squares: s_min,
            residual_rms_percentage_points: pct((s_min / n_cases).sqrt()),
            range: protocol.drag_range,
            evaluations: fit.evaluations,
            scan: fit.scan,
            load_n_m_s_rad: protocol.amplitude_load_n_m_s_rad,
            cases: protocol
                .cases
                .iter()
                .zip(&sweep.ratio)
                .map(|(c, &r)| CalibrationCase {
                    name: c.name.clone(),
                    measured_amplitude_ratio_pct: pct(c.measured_amplitude_ratio),
                    twin_amplitude_ratio_pct: pct(r),
                })
                .collect(),
            drag_area,
            scenario_files_drag_coefficient: files_drag,
            without_drag,
            at_bound,
        },
        mass_test,
        runs,
        record_s: protocol.record_s,
        tolerance_basis: TOLERANCE_BASIS
            .iter()
            .map(|(k, v)| [k.to_string(), v.to_string()])
            .collect(),
        sensitivity,
        case_traces: sweep.traces,
        mass_traces: mass.traces,
    })
}
