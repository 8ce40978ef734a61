//! The calibration: χ² of every quantitative tank observation (the three M1 amplitude
//! ratios and the M3 powers and efficiencies) as a function of the mechanism's loss
//! parameters and C_d, minimised within the admissible bounds once per flywheel
//! hypothesis, with a profile and an interval per parameter and, per observation, the
//! closest any admissible point of the search came to it.

use std::time::Instant;

use serde::Serialize;

use crate::model::ModelKind;
use crate::run::Setup;

use super::calibration::{mass_setup, with_load};
use super::observations::within_tolerance;
use super::optimise::{self, Minimum, ProfilePoint};
use super::protocol::{regular, source_name, ParameterKind, ParameterSpec};
use super::report::amplitude_ratio;
use super::{pct, run_model, Protocol, Result, ValidationError};

/// Sets parameter `kind` to `value` in a setup (scenario and force element agree).
pub(super) fn set_parameter(s: &mut Setup, kind: ParameterKind, value: f64) {
    let losses = &mut s.scenario.pto.losses;
    match kind {
        ParameterKind::DragCoefficient => {
            s.hydro.set_drag_coefficient(value);
            s.scenario.buoy.drag_coefficient = value;
        }
        ParameterKind::MeshEfficiency => {
            losses.rack_mesh_efficiency = value;
            losses.gear_mesh_efficiency = value;
        }
        ParameterKind::GuideFriction => losses.guide_friction_coefficient = value,
        ParameterKind::ClutchDrag => losses.clutch_drag_torque_n_m = value,
        ParameterKind::BearingDrag => losses.bearing_drag_torque_n_m = value,
        ParameterKind::FlywheelInertia => s.scenario.pto.flywheel_inertia_kg_m2 = value,
    }
}

/// The value of parameter `kind` in a setup (the rack's mesh efficiency for both
/// meshes).
pub(super) fn get_parameter(s: &Setup, kind: ParameterKind) -> f64 {
    let losses = &s.scenario.pto.losses;
    match kind {
        ParameterKind::DragCoefficient => s.scenario.buoy.drag_coefficient,
        ParameterKind::MeshEfficiency => losses.rack_mesh_efficiency,
        ParameterKind::GuideFriction => losses.guide_friction_coefficient,
        ParameterKind::ClutchDrag => losses.clutch_drag_torque_n_m,
        ParameterKind::BearingDrag => losses.bearing_drag_torque_n_m,
        ParameterKind::FlywheelInertia => s.scenario.pto.flywheel_inertia_kg_m2,
    }
}

/// Parameter values applied to every chapter-3 setup of the protocol (none: the
/// scenario files' values as they are).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Applied(pub Vec<(ParameterKind, f64)>);

impl Applied {
    /// A copy of `setup` with these values.
    pub(super) fn apply(&self, setup: &Setup) -> Setup {
        let mut s = setup.clone();
        for &(k, v) in &self.0 {
            set_parameter(&mut s, k, v);
        }
        s
    }
}

/// One term of χ²: an observation, its measured value and tolerance, and the twin's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChiSquareTerm {
    /// The observation.
    pub name: String,
    /// Unit (`%` or `W`).
    pub unit: String,
    /// The study's value.
    pub measured: f64,
    /// Its tolerance (one standard uncertainty).
    pub tolerance: f64,
    /// The twin's value.
    pub twin: f64,
    /// (twin − measured) / tolerance.
    pub deviation: f64,
    /// Whether |twin − measured| ≤ tolerance.
    pub pass: bool,
}

impl ChiSquareTerm {
    /// A one-sided term: the study's value is a bound (`measured`), the twin's counts
    /// only on the wrong side of it, (twin − bound)/tolerance there, 0 on the right side
    /// (below the bound when `below`, else above). Passes on the right side.
    fn one_sided(
        name: String,
        unit: &str,
        bound: f64,
        tolerance: f64,
        twin: f64,
        below: bool,
    ) -> Self {
        let wrong = if below { twin > bound } else { twin < bound };
        ChiSquareTerm {
            name,
            unit: unit.into(),
            measured: bound,
            tolerance,
            twin,
            deviation: if wrong {
                (twin - bound) / tolerance
            } else {
                0.0
            },
            pass: !wrong,
        }
    }

    fn new(name: String, unit: &str, measured: f64, tolerance: f64, twin: f64) -> Self {
        ChiSquareTerm {
            name,
            unit: unit.into(),
            measured,
            tolerance,
            twin,
            deviation: (twin - measured) / tolerance,
            pass: within_tolerance(twin, measured, tolerance),
        }
    }
}

/// χ² of a set of terms.
pub fn chi_square(terms: &[ChiSquareTerm]) -> f64 {
    terms.iter().map(|t| t.deviation * t.deviation).sum()
}

/// The objective of the calibration: the M1 wave cases at the protocol's load and the
/// mass test's heaviest buoy, prepared once; each evaluation costs four runs.
#[derive(Debug, Clone)]
pub struct ChiSquareObjective {
    /// One setup per wave case (M1, the protocol's load).
    pub cases: Vec<Setup>,
    /// The mass test's heaviest buoy.
    pub heaviest: Setup,
    /// Per tilt case of the protocol, its wave at the first and the last tilt (M1, the
    /// protocol's load).
    pub tilted: Vec<[Setup; 2]>,
    /// The model that runs.
    pub model: ModelKind,
    protocol: Protocol,
}

impl ChiSquareObjective {
    /// Prepares the runs of a protocol with the overrides applied.
    pub fn new(protocol: &Protocol, model: ModelKind, overrides: &[String]) -> Result<Self> {
        let mut cases = Vec::with_capacity(protocol.cases.len());
        for case in &protocol.cases {
            let scn = crate::scenario::Scenario::load(&case.scenario, overrides)?;
            regular(&scn)?;
            let setup = crate::run::setup(&scn)?;
            cases.push(with_load(&setup, protocol.amplitude_load_n_m_s_rad));
        }
        let mass_case = super::calibration::mass_case(protocol)?;
        let m3 = protocol.mass.masses_kg.last().copied().unwrap_or(f64::NAN);
        let heaviest = mass_setup(protocol, overrides, mass_case, m3)?;
        let mut tilted = Vec::with_capacity(protocol.tilt_cases.len());
        if let (Some(&first), Some(&last)) = (protocol.tilts_deg.first(), protocol.tilts_deg.last())
        {
            for &ci in &protocol.tilt_cases {
                let Some(case) = protocol.cases.get(ci) else {
                    continue;
                };
                let at = |tilt: f64| -> Result<Setup> {
                    let mut sets = overrides.to_vec();
                    sets.push(format!("frame.tilt_deg={tilt:?}"));
                    let scn = crate::scenario::Scenario::load(&case.scenario, &sets)?;
                    Ok(with_load(
                        &crate::run::setup(&scn)?,
                        protocol.amplitude_load_n_m_s_rad,
                    ))
                };
                tilted.push([at(first)?, at(last)?]);
            }
        }
        Ok(Self {
            cases,
            heaviest,
            tilted,
            model,
            protocol: protocol.clone(),
        })
    }

    /// The χ² terms with `applied` values.
    pub fn terms(&self, applied: &Applied) -> Result<Vec<ChiSquareTerm>> {
        let p = &self.protocol;
        let tol = p.tolerances;
        let mut terms = Vec::with_capacity(self.cases.len() + 4);
        for (case, setup) in p.cases.iter().zip(&self.cases) {
            let out = run_model(self.model, &applied.apply(setup))?;
            let ratio = amplitude_ratio(&out, &source_name(&setup.scenario))?;
            terms.push(ChiSquareTerm::new(
                format!("M1 amplitude ratio, {}", case.name),
                "%",
                pct(case.measured_amplitude_ratio),
                pct(tol.amplitude_ratio),
                pct(ratio),
            ));
        }
        let out = run_model(self.model, &applied.apply(&self.heaviest))?;
        let s = &out.summary;
        let mt = &p.mass;
        let m3 = format!("M3 = {} kg", self.heaviest.scenario.buoy.mass_kg);
        let missing = |what: &str| ValidationError::MissingFigure {
            run: m3.clone(),
            figure: what.into(),
        };
        let eta = s.pto_efficiency.ok_or_else(|| missing("PTO efficiency"))?;
        let cwr = s
            .capture_width_ratio
            .ok_or_else(|| missing("capture width ratio"))?;
        terms.push(ChiSquareTerm::new(
            format!("generated power, {m3}"),
            "W",
            mt.measured_generated_power_w,
            tol.power_fraction * mt.measured_generated_power_w,
            s.mean_generated_power_w,
        ));
        terms.push(ChiSquareTerm::new(
            format!("absorbed power, {m3}"),
            "W",
            mt.measured_absorbed_power_w,
            tol.power_fraction * mt.measured_absorbed_power_w,
            s.mean_absorbed_power_w,
        ));
        terms.push(ChiSquareTerm::new(
            format!("PTO efficiency P_g/P_a, {m3}"),
            "%",
            pct(mt.measured_pto_efficiency),
            pct(tol.efficiency),
            pct(eta),
        ));
        terms.push(ChiSquareTerm::new(
            format!("capture width ratio P_a/P_c, {m3}"),
            "%",
            pct(mt.measured_capture_width_ratio),
            pct(tol.efficiency),
            pct(cwr),
        ));
        let span = match (p.tilts_deg.first(), p.tilts_deg.last()) {
            (Some(a), Some(b)) => format!("{a}° → {b}°"),
            _ => String::new(),
        };
        for ((&ci, &rises), [flat, tilted]) in
            p.tilt_cases.iter().zip(&p.tilt_rises).zip(&self.tilted)
        {
            let e0 = run_model(self.model, &applied.apply(flat))?
                .summary
                .mean_generated_power_w;
            let e1 = run_model(self.model, &applied.apply(tilted))?
                .summary
                .mean_generated_power_w;
            let name = p.cases.get(ci).map_or("", |c| c.name.as_str());
            terms.push(ChiSquareTerm::one_sided(
                format!(
                    "energy change with tilt {span}, {name} ({} in the tank)",
                    if rises { "rose" } else { "fell" }
                ),
                "%",
                0.0,
                pct(tol.tilt_change),
                pct(e1 / e0 - 1.0),
                !rises,
            ));
        }
        Ok(terms)
    }
}

/// The best fit under one flywheel hypothesis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Hypothesis {
    /// "chapter 3", "chapter 5", or "given" (`--set pto.flywheel_inertia_kg_m2`).
    pub name: String,
    /// The flywheel inertia of the chapter-3 tests, kg·m².
    pub flywheel_inertia_kg_m2: f64,
    /// The fitted values, in the order of the protocol's parameters.
    pub values: Vec<f64>,
    /// Per parameter, whether its value lies on a bound.
    pub at_bound: Vec<bool>,
    /// χ² at the fit.
    pub chi_square: f64,
    /// Its terms.
    pub terms: Vec<ChiSquareTerm>,
    /// Objective evaluations (four runs each).
    pub evaluations: usize,
}

/// The profile of one parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Profile {
    /// The parameter.
    pub parameter: String,
    /// Its unit.
    pub unit: String,
    /// Its admissible bounds.
    pub bounds: [f64; 2],
    /// The profile: χ² with the other parameters re-optimised.
    pub points: Vec<ProfilePoint>,
    /// Values with χ² ≤ χ²_min + 1 (None when held fixed by `--set`).
    pub interval: Option<[f64; 2]>,
    /// Whether the interval's ends are the bounds.
    pub interval_at_bound: [bool; 2],
}

/// How close the search came to one observation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reach {
    /// The observation.
    pub name: String,
    /// Unit.
    pub unit: String,
    /// The study's value.
    pub measured: f64,
    /// Its tolerance.
    pub tolerance: f64,
    /// The twin at the best fit.
    pub twin_at_fit: f64,
    /// Whether it passes at the best fit.
    pub pass_at_fit: bool,
    /// The twin's value at the admissible point of the search closest to it.
    pub closest_twin: f64,
    /// That point's |twin − measured| / tolerance.
    pub closest_deviation: f64,
    /// Whether any admissible point of the search was within the tolerance.
    pub reachable: bool,
}

/// The calibration as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// Whether `--calibrate` fitted the values used.
    pub fitted: bool,
    /// The model χ² is computed with.
    pub model: String,
    /// C_d of every run.
    pub drag_coefficient: f64,
    /// C_d written in the scenario files (before any override).
    pub scenario_files_drag_coefficient: f64,
    /// χ² at the values used, and its terms.
    pub chi_square: f64,
    /// The terms at the values used.
    pub terms: Vec<ChiSquareTerm>,
    /// One best fit per flywheel hypothesis (empty without `--calibrate`).
    pub hypotheses: Vec<Hypothesis>,
    /// The hypothesis with the lower χ².
    pub favoured: Option<String>,
    /// χ² of the other hypothesis minus the favoured one's.
    pub delta_chi_square: Option<f64>,
    /// exp(−Δχ²/2): the other hypothesis's likelihood relative to the favoured one.
    pub likelihood_ratio: Option<f64>,
    /// Profiles under the favoured hypothesis.
    pub profiles: Vec<Profile>,
    /// Per observation, the best reachable deviation over every point evaluated.
    pub reach: Vec<Reach>,
    /// Objective evaluations in all.
    pub evaluations: usize,
    /// Evaluations whose runs failed (unstable): counted as χ² = ∞, with the first
    /// failure's message.
    pub failed_evaluations: usize,
    /// The first failure's message, if any.
    pub first_failure: Option<String>,
    /// Wall time of the calibration, s.
    pub run_time_s: f64,
}

/// The outcome of [`calibrate`]: the report's part, and the values every run uses.
pub(super) struct Calibrated {
    pub(super) record: Calibration,
    pub(super) applied: Applied,
}

/// The values of a point `x` of the protocol's parameters, plus the fixed ones and the
/// flywheel.
fn applied_at(protocol: &Protocol, x: &[f64], flywheel_kg_m2: f64) -> Applied {
    let mut v: Vec<(ParameterKind, f64)> = protocol
        .parameters
        .iter()
        .zip(x)
        .map(|(p, &v)| (p.kind, v))
        .collect();
    v.extend(protocol.fixed.iter().map(|f| (f.kind, f.value)));
    v.push((ParameterKind::FlywheelInertia, flywheel_kg_m2));
    Applied(v)
}

/// The bounds of the search: a parameter whose key the overrides give is held at its
/// value there.
fn search_bounds(params: &[ParameterSpec], given: &[String], base: &Setup) -> Vec<[f64; 2]> {
    params
        .iter()
        .map(|p| {
            if p.kind.keys().iter().any(|k| given.iter().any(|g| g == k)) {
                let v = get_parameter(base, p.kind);
                [v, v]
            } else {
                p.bounds
            }
        })
        .collect()
}

/// The calibration with the scenario files' values as they are (no fit).
pub(super) fn uncalibrated(objective: &ChiSquareObjective, files_c_d: f64) -> Result<Calibrated> {
    let terms = objective.terms(&Applied::default())?;
    let c_d = objective
        .cases
        .first()
        .map_or(f64::NAN, |s| s.scenario.buoy.drag_coefficient);
    Ok(Calibrated {
        record: Calibration {
            fitted: false,
            model: objective.model.name().into(),
            drag_coefficient: c_d,
            scenario_files_drag_coefficient: files_c_d,
            chi_square: chi_square(&terms),
            terms,
            hypotheses: Vec::new(),
            favoured: None,
            delta_chi_square: None,
            likelihood_ratio: None,
            profiles: Vec::new(),
            reach: Vec::new(),
            evaluations: 1,
            failed_evaluations: 0,
            first_failure: None,
            run_time_s: 0.0,
        },
        applied: Applied::default(),
    })
}

/// Every term ever evaluated, reduced to the closest per observation.
struct Tracker {
    closest: Vec<Option<ChiSquareTerm>>,
    failed: usize,
    first_failure: Option<String>,
}

impl Tracker {
    /// χ² of `applied`, the terms recorded; a failed run (the model went unstable) is
    /// χ² = ∞ and counted, any other error is returned.
    fn evaluate(&mut self, objective: &ChiSquareObjective, applied: &Applied) -> Result<f64> {
        match objective.terms(applied) {
            Ok(terms) => {
                self.record(&terms);
                Ok(chi_square(&terms))
            }
            Err(ValidationError::Run(e)) if !e.is_bad_input() => {
                self.failed += 1;
                self.first_failure.get_or_insert_with(|| e.to_string());
                Ok(f64::INFINITY)
            }
            Err(e) => Err(e),
        }
    }

    fn record(&mut self, terms: &[ChiSquareTerm]) {
        self.closest.resize(terms.len(), None);
        for (c, t) in self.closest.iter_mut().zip(terms) {
            if c.as_ref()
                .is_none_or(|c| t.deviation.abs() < c.deviation.abs())
            {
                *c = Some(t.clone());
            }
        }
    }
}

/// Fits the protocol's parameters under each flywheel hypothesis, profiles each under
/// the favoured one, and records how close the search came to each observation.
/// `given` are the keys the overrides set (held fixed).
pub(super) fn calibrate(
    protocol: &Protocol,
    objective: &ChiSquareObjective,
    given: &[String],
    files_c_d: f64,
) -> Result<Calibrated> {
    let wall = Instant::now();
    let base = objective
        .cases
        .first()
        .ok_or_else(|| ValidationError::MissingFigure {
            run: "calibration".into(),
            figure: "wave case".into(),
        })?;
    let bounds = search_bounds(&protocol.parameters, given, base);
    let start: Vec<f64> = bounds.iter().map(|[lo, hi]| 0.5 * (lo + hi)).collect();
    let hypotheses: Vec<(String, f64)> = if given.iter().any(|g| g == "pto.flywheel_inertia_kg_m2")
    {
        vec![(
            "given".into(),
            get_parameter(base, ParameterKind::FlywheelInertia),
        )]
    } else {
        protocol.flywheel_hypotheses.clone()
    };
    let mut tracker = Tracker {
        closest: Vec::new(),
        failed: 0,
        first_failure: None,
    };
    let mut evaluations = 0usize;
    let mut fits: Vec<(Hypothesis, Minimum)> = Vec::new();
    for (name, i_fl) in &hypotheses {
        let mut f = |x: &[f64]| -> Result<f64> {
            evaluations += 1;
            tracker.evaluate(objective, &applied_at(protocol, x, *i_fl))
        };
        let m = optimise::minimise(&mut f, &bounds, &start, protocol.fit_search)?;
        let terms = objective.terms(&applied_at(protocol, &m.x, *i_fl))?;
        fits.push((
            Hypothesis {
                name: name.clone(),
                flywheel_inertia_kg_m2: *i_fl,
                values: m.x.clone(),
                at_bound: m.at_bound.clone(),
                chi_square: m.value,
                terms,
                evaluations: m.evaluations,
            },
            m,
        ));
    }
    let fi = (0..fits.len())
        .min_by(|&a, &b| fits[a].0.chi_square.total_cmp(&fits[b].0.chi_square))
        .unwrap_or(0);
    let (best, best_min) = fits
        .get(fi)
        .cloned()
        .ok_or_else(|| ValidationError::MissingFigure {
            run: "calibration".into(),
            figure: "flywheel hypothesis".into(),
        })?;
    let delta = fits
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != fi)
        .map(|(_, (h, _))| h.chi_square - best.chi_square)
        .reduce(f64::min);
    let profiles = profiles(
        protocol,
        objective,
        &bounds,
        &best,
        &best_min,
        &mut tracker,
        &mut evaluations,
    )?;
    let reach = best
        .terms
        .iter()
        .zip(&tracker.closest)
        .map(|(t, c)| {
            let c = c.clone().unwrap_or_else(|| t.clone());
            Reach {
                name: t.name.clone(),
                unit: t.unit.clone(),
                measured: t.measured,
                tolerance: t.tolerance,
                twin_at_fit: t.twin,
                pass_at_fit: t.pass,
                closest_twin: c.twin,
                closest_deviation: c.deviation.abs(),
                reachable: c.pass,
            }
        })
        .collect();
    let applied = applied_at(protocol, &best.values, best.flywheel_inertia_kg_m2);
    let c_d = protocol
        .parameters
        .iter()
        .zip(&best.values)
        .find(|(p, _)| p.kind == ParameterKind::DragCoefficient)
        .map_or(f64::NAN, |(_, v)| *v);
    Ok(Calibrated {
        record: Calibration {
            fitted: true,
            model: objective.model.name().into(),
            drag_coefficient: c_d,
            scenario_files_drag_coefficient: files_c_d,
            chi_square: best.chi_square,
            terms: best.terms.clone(),
            favoured: Some(best.name.clone()),
            delta_chi_square: delta,
            likelihood_ratio: delta.map(|d| (-d / 2.0).exp()),
            hypotheses: fits.into_iter().map(|(h, _)| h).collect(),
            profiles,
            reach,
            evaluations,
            failed_evaluations: tracker.failed,
            first_failure: tracker.first_failure.clone(),
            run_time_s: wall.elapsed().as_secs_f64(),
        },
        applied,
    })
}

/// The profile of every parameter not held fixed, under hypothesis `best`.
fn profiles(
    protocol: &Protocol,
    objective: &ChiSquareObjective,
    bounds: &[[f64; 2]],
    best: &Hypothesis,
    best_min: &Minimum,
    tracker: &mut Tracker,
    evaluations: &mut usize,
) -> Result<Vec<Profile>> {
    let i_fl = best.flywheel_inertia_kg_m2;
    let mut out = Vec::new();
    for (i, p) in protocol.parameters.iter().enumerate() {
        let [lo, hi] = bounds[i];
        if hi <= lo {
            out.push(Profile {
                parameter: p.name.clone(),
                unit: p.unit.clone(),
                bounds: p.bounds,
                points: Vec::new(),
                interval: None,
                interval_at_bound: [false, false],
            });
            continue;
        }
        let mut f = |x: &[f64]| -> Result<f64> {
            *evaluations += 1;
            tracker.evaluate(objective, &applied_at(protocol, x, i_fl))
        };
        let points = optimise::profile(
            &mut f,
            bounds,
            &best_min.x,
            i,
            protocol.profile_points,
            protocol.profile_search,
        )?;
        let chi_min = points
            .iter()
            .map(|q| q.chi_square)
            .fold(best.chi_square, f64::min);
        let iv = optimise::interval(&points, chi_min);
        out.push(Profile {
            parameter: p.name.clone(),
            unit: p.unit.clone(),
            bounds: p.bounds,
            points,
            interval: iv.map(|(v, _)| v),
            interval_at_bound: iv.map_or([false, false], |(_, b)| b),
        });
    }
    Ok(out)
}
