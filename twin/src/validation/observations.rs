//! The observations of MODEL.md §5 against the twin: each check, its tolerance, the
//! twin's detail behind its value and, where it disagrees, the physical reason believed.

use serde::Serialize;
use serde_json::{json, Value};

use crate::run::Setup;

use super::calibration::{same_load, LoadSweep, MassOutcome};
use super::trend::TiltPoint;
use super::{
    pct, Protocol, Result, RunRecord, Sensitivity, ValidationError, WaveCase,
    CHAPTER5_FLYWHEEL_KG_M2,
};

/// The pass rule of a numeric observation: |twin − measured| ≤ tolerance (with a
/// relative slack of 1e-12 for the rounding of the tolerance itself).
pub fn within_tolerance(twin: f64, measured: f64, tolerance: f64) -> bool {
    (twin - measured).abs() <= tolerance * (1.0 + 1e-12)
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
    /// A numeric observation: passes when |twin − measured| ≤ `tolerance` (in `unit`).
    pub fn numeric(name: &str, unit: &str, measured: f64, twin: f64, tolerance: f64) -> Self {
        let difference = twin - measured;
        Observation {
            name: name.to_string(),
            measured: json!(measured),
            twin: json!(twin),
            difference: Some(difference),
            tolerance: json!(tolerance),
            pass: within_tolerance(twin, measured, tolerance),
            unit: unit.to_string(),
            note: String::new(),
            cause: String::new(),
        }
    }

    /// A qualitative observation: passes when `twin` equals `measured`.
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

    /// Sets the twin's detail behind its value.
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

/// What the observations are made of: the protocol and its runs at the calibrated C_d.
pub(super) struct Evidence<'a> {
    /// The protocol.
    pub(super) protocol: &'a Protocol,
    /// The calibration's setups, one per wave case (M1, the protocol's load).
    pub(super) setups: &'a [Setup],
    /// The M1 amplitude ratios (%) without drag, in case order.
    pub(super) without_drag_pct: &'a [f64],
    /// The C_d of every run.
    pub(super) c_d: f64,
    /// The wave cases at every load.
    pub(super) sweep: &'a LoadSweep,
    /// The wave case of the mass test.
    pub(super) mass_case: &'a WaveCase,
    /// The mass test's runs.
    pub(super) mass: &'a MassOutcome,
    /// The diagnostic runs of the heaviest buoy.
    pub(super) sensitivity: &'a [Sensitivity],
    /// The tilt trend's runs.
    pub(super) tilt: &'a [TiltPoint],
}

/// Every observation of MODEL.md §5, in the report's order.
pub(super) fn observations(e: &Evidence) -> Result<Vec<Observation>> {
    let protocol = e.protocol;
    let mut observations: Vec<Observation> = protocol
        .cases
        .iter()
        .enumerate()
        .map(|(ci, case)| amplitude_ratio_observation(e, ci, case))
        .collect();
    for (ci, case) in protocol.cases.iter().enumerate() {
        observations.push(amplitude_trend_observation(e.sweep, ci, case));
    }
    observations.push(most_energy_observation(protocol, e.sweep, e.mass_case));
    for (ci, case) in protocol.cases.iter().enumerate() {
        observations.push(best_load_observation(e.sweep, ci, case));
    }
    observations.push(mass_order_observation(protocol, e.mass_case, e.mass));
    if let Some((_, m3)) = e.mass.records.last() {
        observations.extend(heaviest_mass_observations(e, m3)?);
    }
    for (&ci, &rises) in protocol.tilt_cases.iter().zip(&protocol.tilt_rises) {
        if let Some(case) = protocol.cases.get(ci) {
            observations.push(tilt_observation(e, case, rises));
        }
    }
    Ok(observations)
}

/// Whether the energy of a tilt case moves with the tilt as it did in the tank: falls
/// (or rises) at every step of the tilts tried.
fn tilt_observation(e: &Evidence, case: &WaveCase, rises: bool) -> Observation {
    let points: Vec<&TiltPoint> = e.tilt.iter().filter(|p| p.case == case.name).collect();
    let energies: Vec<f64> = points.iter().map(|p| p.record_energy_j).collect();
    let word = |up: bool| {
        if up {
            "rises monotonically"
        } else {
            "falls monotonically"
        }
    };
    let twin = if energies.windows(2).all(|w| w[1] > w[0]) {
        word(true)
    } else if energies.windows(2).all(|w| w[1] < w[0]) {
        word(false)
    } else {
        "neither"
    };
    let detail = points
        .iter()
        .map(|p| format!("{:.1} J at {}°", p.record_energy_j, p.tilt_deg))
        .collect::<Vec<_>>()
        .join(", ");
    let change = match (energies.first(), energies.last()) {
        (Some(a), Some(b)) if *a != 0.0 => pct(b / a - 1.0),
        _ => f64::NAN,
    };
    Observation::qualitative(
        &format!(
            "energy vs frame tilt, {} (R_u = {})",
            case.name, e.protocol.amplitude_load_n_m_s_rad
        ),
        json!(word(rises)),
        json!(twin),
        "same (strictly, at every step of the tilts tried; a χ² term on the change from \
         the first to the last tilt, one-sided)",
    )
    .note(format!("{detail}; change {change:+.2} %"))
    .cause_if_off(
        "The twin's tilt paths (restoring force S·cos²β, excitation and radiation projected \
         on the shaft, the weight's couple on the guide's bushings) move the energy of both \
         cases the same way at the admissible parameters; see docs/validation/tilt.md for \
         each path's share and what no admissible parameter set reproduces.",
    )
}

/// The M1 amplitude ratio of wave case `ci` at the protocol's load (the calibration
/// target).
fn amplitude_ratio_observation(e: &Evidence, ci: usize, case: &WaveCase) -> Observation {
    let (protocol, c_d) = (e.protocol, e.c_d);
    let tol = protocol.tolerances;
    let ratio = e.sweep.ratio[ci];
    let r0 = e.without_drag_pct.get(ci).copied().unwrap_or(f64::NAN);
    let omega_n = e.setups.get(ci).map_or(f64::NAN, |s| {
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
        "a term of χ²; C_d = {c_d:.3}; without drag {r0:.1} %; undamped heave \
         natural frequency √(C33/(M + A33(∞))) = {omega_n:.2} rad/s"
    ));
    let cause = if ratio > case.measured_amplitude_ratio {
        format!(
            "Damping within the admissible bounds does not bring it down (without drag \
             the twin gives {r0:.0} % here; the calibration's reach gives the closest any \
             admissible parameter set came). {}",
            case.reason_if_twin_high
                .replace("{omega_n}", &format!("{omega_n:.1}"))
        )
    } else {
        format!(
            "Too much damping here: without drag the twin gives {r0:.0} %; the drag that \
             the other cases ask for acts most in this case, where the buoy is fastest. {}",
            case.reason_if_twin_low
        )
    };
    o.cause_if_off(cause.trim())
}

/// Whether the buoy amplitude of wave case `ci` falls as the load grows over the loads
/// tried in that case.
fn amplitude_trend_observation(sweep: &LoadSweep, ci: usize, case: &WaveCase) -> Observation {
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
    )
}

/// Whether the mass test's wave case (case 2) gives the most energy at every load.
fn most_energy_observation(
    protocol: &Protocol,
    sweep: &LoadSweep,
    mass_case: &WaveCase,
) -> Observation {
    let case2 = protocol.mass.case;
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
    )
}

/// The load of those tried in wave case `ci` that gives the most energy.
fn best_load_observation(sweep: &LoadSweep, ci: usize, case: &WaveCase) -> Observation {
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
    Observation::numeric(
        &format!("best R_u among those tried, {}", case.name),
        "N·m·s/rad",
        case.measured_best_load_n_m_s_rad,
        best_load,
        0.0,
    )
    .note(detail)
    .cause_if_off(&cause)
}

/// The order of the mass test's buoys by energy (the study: heaviest first).
fn mass_order_observation(
    protocol: &Protocol,
    mass_case: &WaveCase,
    mass: &MassOutcome,
) -> Observation {
    let mt = &protocol.mass;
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
    )
}

/// A figure of diagnostic run `i` (NaN without it).
fn sensitivity_figure(sensitivity: &[Sensitivity], i: usize, f: fn(&RunRecord) -> f64) -> f64 {
    sensitivity.get(i).map_or(f64::NAN, |s| f(&s.run))
}

/// The powers and efficiencies of the heaviest buoy `m3` of the mass test.
fn heaviest_mass_observations(e: &Evidence, m3: &RunRecord) -> Result<Vec<Observation>> {
    let m3_name = format!("M3 = {} kg", m3.mass_kg);
    let mut observations = vec![
        generated_power_observation(e, m3, &m3_name),
        absorbed_power_observation(e, m3, &m3_name),
        half_available_observation(e.protocol, e.mass, m3),
    ];
    let missing = |what: &str| ValidationError::MissingFigure {
        run: m3_name.clone(),
        figure: what.into(),
    };
    let eta_pto = m3
        .pto_efficiency_pct
        .ok_or_else(|| missing("PTO efficiency"))?;
    observations.push(pto_efficiency_observation(e, eta_pto, &m3_name));
    let cwr = m3
        .capture_width_ratio_pct
        .ok_or_else(|| missing("capture width ratio"))?;
    observations.push(capture_width_observation(e.protocol, m3, cwr, &m3_name));
    Ok(observations)
}

/// The heaviest buoy's mean generated power.
fn generated_power_observation(e: &Evidence, m3: &RunRecord, m3_name: &str) -> Observation {
    let mt = &e.protocol.mass;
    let tol = e.protocol.tolerances;
    let g0 = sensitivity_figure(e.sensitivity, 0, |r| r.mean_generated_power_w);
    let gf = sensitivity_figure(e.sensitivity, 1, |r| r.mean_generated_power_w);
    let gb = sensitivity_figure(e.sensitivity, 2, |r| r.mean_generated_power_w);
    let reflected_kg = e.mass.heaviest.as_ref().map_or(f64::NAN, |s| {
        let ratio = s.scenario.pto.gear_ratio / s.scenario.pto.pinion_radius_m;
        CHAPTER5_FLYWHEEL_KG_M2 * ratio * ratio
    });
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
                "The shortfall follows the absorbed power: at the fitted losses the PTO \
                 efficiency is within its tolerance, so what is missing is power the buoy \
                 takes from the wave, which no admissible drag, flywheel or loss raises \
                 further (the calibration's reach gives the closest admissible value). \
                 Sensitivity runs: without drag {g0:.1} W; with the chapter-5 flywheel \
                 (I_fl = {CHAPTER5_FLYWHEEL_KG_M2} kg·m², {reflected_kg:.0} kg at the \
                 rack while a clutch is engaged) {gf:.1} W; with both {gb:.1} W."
            )
        } else {
            "The rig's drivetrain loses energy the model does not carry (backlash impacts \
                 at every reversal, the torque disturbances at the peaks, MODEL.md §5)."
                .to_string()
        },
    )
}

/// The heaviest buoy's mean absorbed power.
fn absorbed_power_observation(e: &Evidence, m3: &RunRecord, m3_name: &str) -> Observation {
    let mt = &e.protocol.mass;
    let tol = e.protocol.tolerances;
    let af = sensitivity_figure(e.sensitivity, 1, |r| r.mean_absorbed_power_w);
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
    .cause_if_off(
        &if m3.mean_absorbed_power_w < mt.measured_absorbed_power_w {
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
        },
    )
}

/// Half the power available to the heaviest buoy, ½·P_c.
fn half_available_observation(
    protocol: &Protocol,
    mass: &MassOutcome,
    m3: &RunRecord,
) -> Observation {
    let mt = &protocol.mass;
    let tol = protocol.tolerances;
    let half_pc = 0.5 * m3.available_power_w;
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
    )
}

/// The heaviest buoy's PTO efficiency P_g/P_a, `eta_pto` (%).
fn pto_efficiency_observation(e: &Evidence, eta_pto: f64, m3_name: &str) -> Observation {
    let mt = &e.protocol.mass;
    let tol = e.protocol.tolerances;
    let e0 = e
        .sensitivity
        .first()
        .and_then(|s| s.run.pto_efficiency_pct)
        .unwrap_or(f64::NAN);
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
            "In the twin P_a − P_g is the mechanism's losses plus drag (see the loss \
             breakdown), and the drag in use takes its share of P_a before the PTO (without drag \
             η_pto = {e0:.1} %). The measured 80.4 % leaves at most a fifth of P_a for \
             friction and drag together, so the damping missing from the amplitude \
             ratios is probably not viscous drag on the buoy."
        )
    } else {
        "The twin's drivetrain has no backlash, mesh losses or bearing drag beyond the \
         identified shaft friction."
            .to_string()
    })
}

/// The heaviest buoy's capture width ratio P_a/P_c, `cwr` (%).
fn capture_width_observation(
    protocol: &Protocol,
    m3: &RunRecord,
    cwr: f64,
    m3_name: &str,
) -> Observation {
    let mt = &protocol.mass;
    let tol = protocol.tolerances;
    Observation::numeric(
        &format!("capture width ratio P_a/P_c, {m3_name}"),
        "%",
        pct(mt.measured_capture_width_ratio),
        cwr,
        pct(tol.efficiency),
    )
    .note(format!("P_c = {:.2} W", m3.available_power_w))
    .cause_if_off("It follows the absorbed power (P_c is the same in both): see there.")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pass_follows_from_the_value_and_the_tolerance() {
        // Measured 25 W, tolerance 15 % = 3.75 W.
        let inside = Observation::numeric("p", "W", 25.0, 25.0 + 3.75 * 0.999, 3.75);
        let edge = Observation::numeric("p", "W", 25.0, 25.0 - 3.75, 3.75);
        let outside = Observation::numeric("p", "W", 25.0, 25.0 + 3.75 * 1.001, 3.75);
        let below = Observation::numeric("p", "W", 25.0, 25.0 - 3.75 * 1.001, 3.75);
        assert!(inside.pass && edge.pass);
        assert!(!outside.pass && !below.pass);
        assert!((outside.severity() - 1.001).abs() < 1e-9);
        // An exact criterion (tolerance 0) passes only on equality.
        assert!(Observation::numeric("b", "N·m·s/rad", 0.2, 0.2, 0.0).pass);
        assert!(!Observation::numeric("b", "N·m·s/rad", 0.2, 0.125, 0.0).pass);
        assert!(within_tolerance(90.0, 80.4, 10.0) && !within_tolerance(90.5, 80.4, 10.0));
    }
}
