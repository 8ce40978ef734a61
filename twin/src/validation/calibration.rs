//! The calibration of C_d on the three M1 amplitude ratios, and the runs of the
//! protocol at the calibrated C_d: the wave cases at every load, the mass test and the
//! diagnostic runs beside it.

use crate::model::ModelKind;
use serde::Serialize;

use crate::run::{self, Setup};
use crate::scenario::Scenario;
use crate::waves;

use super::protocol::{check_overrides, regular, source_name};
use super::report::{amplitude_ratio, record_of};
use super::{
    pct, run_model, HeightCheck, MassTestRecord, Protocol, Result, RunRecord, Trace, TraceGroup,
    ValidationError, WaveCase,
};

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
    pub model: ModelKind,
}

impl AmplitudeObjective {
    /// Prepares the three cases of a protocol with the overrides applied.
    pub fn new(protocol: &Protocol, model: ModelKind, overrides: &[String]) -> Result<Self> {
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
                let out = run_model(self.model, &with_drag(s, c_d))?;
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

/// The legend of a trace at load `r_u`.
fn load_label(r_u: f64) -> String {
    format!("R_u = {r_u}")
}

/// Whether two loads are the same one.
pub(super) fn same_load(a: f64, b: f64) -> bool {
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
pub(super) struct LoadSweep {
    /// The loads, ascending ([`Protocol::all_loads_n_m_s_rad`]), N·m·s/rad.
    pub(super) loads: Vec<f64>,
    /// energy[case][load], J per record.
    pub(super) energy: Vec<Vec<f64>>,
    /// amplitude[case][load], m.
    pub(super) amplitude: Vec<Vec<f64>>,
    /// Ratio (fraction) per case at the protocol's amplitude load.
    pub(super) ratio: Vec<f64>,
    /// Every run, case by case, load by load.
    pub(super) runs: Vec<RunRecord>,
    /// One group per case, a trace per load tried in that case.
    pub(super) traces: Vec<TraceGroup>,
}

impl LoadSweep {
    /// The position of load `r_u` in [`Self::loads`].
    pub(super) fn index(&self, r_u: f64) -> Option<usize> {
        self.loads.iter().position(|&l| same_load(l, r_u))
    }
}

/// Runs every wave case (`setups`, in case order) at every load of the protocol with
/// drag coefficient `c_d`.
pub(super) fn load_sweep(
    protocol: &Protocol,
    model: ModelKind,
    setups: &[Setup],
    c_d: f64,
) -> Result<LoadSweep> {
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
            let out = run_model(model, &s)?;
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
pub(super) struct MassOutcome {
    /// ("M1", record), …
    pub(super) records: Vec<(String, RunRecord)>,
    /// One trace per mass.
    pub(super) traces: TraceGroup,
    /// The heaviest buoy's setup (with C_d), for the diagnostic runs.
    pub(super) heaviest: Option<Setup>,
    /// The wave height of the runs, m.
    pub(super) height_m: f64,
    /// The wave frequency of the runs, rad/s.
    pub(super) frequency_rad_s: f64,
}

/// Runs the mass test in the wave of `case` with drag coefficient `c_d`.
pub(super) fn mass_runs(
    protocol: &Protocol,
    model: ModelKind,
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
        let out = run_model(model, &setup)?;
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

/// The calibration step of the protocol: the objective and C_d, fitted on it or given
/// with `--set buoy.drag_coefficient`.
pub(super) struct Calibrated {
    /// The objective, with one prepared setup per wave case.
    pub(super) objective: AmplitudeObjective,
    /// C_d and its residual (a single evaluation when C_d is given).
    pub(super) fit: Fit,
    /// Whether the overrides gave C_d.
    pub(super) drag_given: bool,
    /// C_d written in the scenario files, before any override.
    pub(super) files_drag_coefficient: f64,
    /// The objective at C_d = 0.
    pub(super) without_drag: ScanPoint,
}

impl Calibrated {
    /// Refuses overrides of the keys the protocol sets, prepares the objective with the
    /// overrides applied and fits C_d unless the overrides give it.
    pub(super) fn new(protocol: &Protocol, model: ModelKind, overrides: &[String]) -> Result<Self> {
        let drag_given = check_overrides(overrides)?;
        let files_drag_coefficient = match protocol.cases.first() {
            Some(c) => Scenario::load(&c.scenario, &[])?.buoy.drag_coefficient,
            None => 0.0,
        };
        let objective = AmplitudeObjective::new(protocol, model, overrides)?;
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
        let without_drag = match fit.scan.first() {
            Some(p) if p.drag_coefficient == 0.0 => p.clone(),
            _ => objective.evaluate(0.0)?,
        };
        Ok(Self {
            objective,
            fit,
            drag_given,
            files_drag_coefficient,
            without_drag,
        })
    }

    /// The C_d every run of the protocol uses.
    pub(super) fn drag_coefficient(&self) -> f64 {
        self.fit.best.drag_coefficient
    }

    /// The calibration as reported; `ratios` are the twin's amplitude ratios (fractions,
    /// case order) of the load sweep at C_d.
    pub(super) fn into_record(self, protocol: &Protocol, ratios: &[f64]) -> Calibration {
        let c_d = self.drag_coefficient();
        let [lo, hi] = protocol.drag_range;
        let at_bound = !self.drag_given
            && ((c_d - lo).abs() <= protocol.drag_tolerance
                || (hi - c_d).abs() <= protocol.drag_tolerance);
        let n_cases = protocol.cases.len().max(1) as f64;
        let s_min = self.fit.best.residual_sum_of_squares;
        Calibration {
            drag_coefficient: c_d,
            fitted: !self.drag_given,
            residual_sum_of_squares: s_min,
            residual_rms_percentage_points: pct((s_min / n_cases).sqrt()),
            range: protocol.drag_range,
            evaluations: self.fit.evaluations,
            scan: self.fit.scan,
            load_n_m_s_rad: protocol.amplitude_load_n_m_s_rad,
            cases: protocol
                .cases
                .iter()
                .zip(ratios)
                .map(|(c, &r)| CalibrationCase {
                    name: c.name.clone(),
                    measured_amplitude_ratio_pct: pct(c.measured_amplitude_ratio),
                    twin_amplitude_ratio_pct: pct(r),
                })
                .collect(),
            drag_area: drag_area(&self.objective.setups),
            scenario_files_drag_coefficient: self.files_drag_coefficient,
            without_drag: self.without_drag,
            at_bound,
        }
    }
}

/// The drag areas of the first case's buoy at rest (zeros without a case).
fn drag_area(setups: &[Setup]) -> DragArea {
    match setups.first() {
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
    }
}

/// The wave case whose frequency the mass test uses.
pub(super) fn mass_case(protocol: &Protocol) -> Result<&WaveCase> {
    let mt = &protocol.mass;
    protocol
        .cases
        .get(mt.case)
        .ok_or_else(|| ValidationError::MissingFigure {
            run: "mass test".into(),
            figure: format!("wave case {}", mt.case + 1),
        })
}

/// Diagnostics behind the explanations: the mass test's heaviest buoy without drag,
/// with chapter 5's flywheel, and with both (none without a heaviest buoy).
pub(super) fn sensitivity_runs(
    model: ModelKind,
    mass: &MassOutcome,
    c_d: f64,
    case: &WaveCase,
    record_s: f64,
) -> Result<Vec<Sensitivity>> {
    let mut sensitivity = Vec::new();
    let Some(heavy) = &mass.heaviest else {
        return Ok(sensitivity);
    };
    let name = |what: &str| format!("M3 = {} kg, {what}", heavy.scenario.buoy.mass_kg);
    let s0 = with_drag(heavy, 0.0);
    let out = run_model(model, &s0)?;
    sensitivity.push(Sensitivity {
        name: name("without drag"),
        changed: format!("C_d = 0 instead of {c_d:.3}"),
        run: record_of("mass", &case.name, &s0, &out, record_s)?,
    });
    let mut sf = heavy.clone();
    sf.scenario.pto.flywheel_inertia_kg_m2 = CHAPTER5_FLYWHEEL_KG_M2;
    let out = run_model(model, &sf)?;
    sensitivity.push(Sensitivity {
        name: name("chapter 5's flywheel"),
        changed: format!(
            "I_fl = {CHAPTER5_FLYWHEEL_KG_M2} kg·m² instead of {} kg·m²",
            heavy.scenario.pto.flywheel_inertia_kg_m2
        ),
        run: record_of("mass", &case.name, &sf, &out, record_s)?,
    });
    let sb = with_drag(&sf, 0.0);
    let out = run_model(model, &sb)?;
    sensitivity.push(Sensitivity {
        name: name("chapter 5's flywheel, without drag"),
        changed: "both of the above".into(),
        run: record_of("mass", &case.name, &sb, &out, record_s)?,
    });
    Ok(sensitivity)
}

/// The mass test's wave: ½·P_c at the candidate heights, the heights the study's
/// figures invert to, and why the height used is what it is. `setups` are the wave
/// cases' (the mass test's case gives the frequency and the water).
pub(super) fn mass_test_record(
    protocol: &Protocol,
    setups: &[Setup],
    mass: &MassOutcome,
) -> Result<MassTestRecord> {
    let mt = &protocol.mass;
    let case_scn = &setups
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
    Ok(MassTestRecord {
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
    })
}
