//! The runs of the protocol with the values in use (the scenario files' or the
//! calibrated ones): the wave cases at every load, the mass test, the diagnostic runs
//! beside it and the tilt trend.

use crate::model::ModelKind;
use serde::Serialize;

use crate::energy::Summary;
use crate::run::{self, Setup};
use crate::scenario::Scenario;
use crate::waves;

use super::fit::Applied;
use super::protocol::regular;
use super::report::record_of;
use super::{
    run_model, HeightCheck, MassTestRecord, Protocol, Result, RunRecord, Trace, TraceGroup,
    ValidationError, WaveCase,
};

/// A setup with the drag coefficient `c_d` (the force element and the scenario agree).
pub(super) fn with_drag(setup: &Setup, c_d: f64) -> Setup {
    let mut s = setup.clone();
    s.hydro.set_drag_coefficient(c_d);
    s.scenario.buoy.drag_coefficient = c_d;
    s
}

/// A setup with the load `r_u`.
pub(super) fn with_load(setup: &Setup, r_u: f64) -> Setup {
    let mut s = setup.clone();
    s.scenario.pto.load_coefficient = r_u;
    s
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
/// the values `applied`.
pub(super) fn load_sweep(
    protocol: &Protocol,
    model: ModelKind,
    setups: &[Setup],
    applied: &Applied,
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
        let base = applied.apply(setup);
        let c_d = base.scenario.buoy.drag_coefficient;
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
    /// The heaviest buoy's setup (with the values in use), for the diagnostic runs.
    pub(super) heaviest: Option<Setup>,
    /// The heaviest buoy's summary (its window's energy flows).
    pub(super) heaviest_summary: Option<Summary>,
    /// The wave height of the runs, m.
    pub(super) height_m: f64,
    /// The wave frequency of the runs, rad/s.
    pub(super) frequency_rad_s: f64,
}

/// The mass test's setup for buoy mass `mass_kg` in the wave of `case`.
pub(super) fn mass_setup(
    protocol: &Protocol,
    overrides: &[String],
    case: &WaveCase,
    mass_kg: f64,
) -> Result<Setup> {
    let mt = &protocol.mass;
    let mut sets = overrides.to_vec();
    sets.push(format!("buoy.mass_kg={mass_kg:?}"));
    sets.push(format!("wave.height_m={:?}", mt.height_m));
    sets.push(format!("pto.load_coefficient={:?}", mt.load_n_m_s_rad));
    let scn = Scenario::load(&case.scenario, &sets)?;
    regular(&scn)?;
    Ok(run::setup(&scn)?)
}

/// Runs the mass test in the wave of `case` with the values `applied`.
pub(super) fn mass_runs(
    protocol: &Protocol,
    model: ModelKind,
    overrides: &[String],
    applied: &Applied,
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
        heaviest_summary: None,
        height_m: mt.height_m,
        frequency_rad_s: f64::NAN,
    };
    for (mi, &m) in mt.masses_kg.iter().enumerate() {
        let setup = applied.apply(&mass_setup(protocol, overrides, case, m)?);
        (outcome.height_m, outcome.frequency_rad_s) = regular(&setup.scenario)?;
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
        outcome.heaviest_summary = Some(out.summary);
    }
    let c_d = outcome
        .heaviest
        .as_ref()
        .map_or(f64::NAN, |s| s.scenario.buoy.drag_coefficient);
    outcome.traces.title = format!(
        "mass test: {}, H = {} m, ω = {} rad/s, R_u = {}, C_d = {c_d:.3}",
        case.name, outcome.height_m, outcome.frequency_rad_s, mt.load_n_m_s_rad
    );
    Ok(outcome)
}

/// Chapter 5's flywheel inertia (MODEL.md §4), for the mass test's diagnostic run.
pub const CHAPTER5_FLYWHEEL_KG_M2: f64 = 0.175;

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
    (height_m, frequency_rad_s): (f64, f64),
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
        height_m,
        frequency_rad_s,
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
