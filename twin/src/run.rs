//! From a scenario to a finished run: builds the wave, the database and the force
//! element, runs a model, and produces the samples and the summary. The caller owns the
//! outputs; an [`Observer`] receives samples as they are made.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::energy::{self, EnergyAudit, Summary};
use crate::hydro::force::{BuoyHydro, HydroConfig, HydrostaticChoice, RadiationChoice};
use crate::hydro::{self, memory, BuoyQuery, Dof, HydroDatabase, HydroError};
use crate::lumped::{idx, Clutch, Integrator, LumpedError, LumpedModel, PtoModel, State};
use crate::pose::JointValues;
use crate::pto::{BrakeLaw, Brmc, ShaftFriction};
use crate::scenario::{self, Scenario, ScenarioError};
use crate::waves::{self, WaveError, WaveField};

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario is wrong.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The hydrodynamic database is wrong or does not fit the scenario.
    #[error(transparent)]
    Hydro(#[from] HydroError),
    /// The wave is wrong.
    #[error(transparent)]
    Wave(#[from] WaveError),
    /// The integration failed.
    #[error(transparent)]
    Integration(#[from] LumpedError),
    /// The energy audit does not close: the integration went wrong.
    #[error(
        "the energy audit does not close: residual {residual_j:.4} J is {:.2} % of the energy put in \
         (limit {:.0} %); the integration went wrong — reduce simulation.dt_s",
        fraction * 100.0, energy::AUDIT_FAIL_FRACTION * 100.0
    )]
    Audit {
        /// Residual.
        residual_j: f64,
        /// Its fraction.
        fraction: f64,
    },
    /// The mechanism description or a multibody parameter is wrong.
    #[error("{0}")]
    Mechanism(String),
    /// The run was stopped by its observer.
    #[error("interrupted at t = {0:.3} s")]
    Interrupted(f64),
}

impl RunError {
    /// Whether the error is the user's input (exit code 2).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            RunError::Scenario(_)
                | RunError::Hydro(_)
                | RunError::Wave(_)
                | RunError::Mechanism(_)
                | RunError::Integration(LumpedError::StepTooLarge(_))
        )
    }
}

/// Result of a run.
pub type Result<T> = std::result::Result<T, RunError>;

/// One row of timeseries.csv.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Sample {
    /// Time.
    pub time_s: f64,
    /// Wave elevation at the buoy's mean position.
    pub wave_elevation_m: f64,
    /// Displacement along the shaft from static equilibrium.
    pub buoy_position_m: f64,
    /// Velocity along the shaft.
    pub buoy_velocity_m_s: f64,
    /// Flywheel speed.
    pub flywheel_speed_rad_s: f64,
    /// Speed the input side imposes on the output shaft, k_g·|l̇|/r_p.
    pub input_speed_rad_s: f64,
    /// 1 when a clutch is engaged.
    pub clutch_engaged: u8,
    /// +1 up-stroke clutch, −1 down-stroke clutch, 0 free.
    pub clutch_direction: i8,
    /// Brake torque.
    pub brake_torque_n_m: f64,
    /// PTO force on the shaft (load + friction).
    pub pto_force_n: f64,
    /// Excitation along the shaft.
    pub excitation_force_n: f64,
    /// Radiation along the shaft (without the added-mass term).
    pub radiation_force_n: f64,
    /// Generated power T_u·θ̇.
    pub generated_power_w: f64,
    /// Hydrostatic (buoyancy − weight) along the shaft.
    pub hydrostatic_force_n: f64,
    /// Drag along the shaft.
    pub drag_force_n: f64,
    /// Shaft friction.
    pub friction_force_n: f64,
    /// Torque through the engaged clutch.
    pub clutch_torque_n_m: f64,
    /// Flywheel angle.
    pub flywheel_angle_rad: f64,
    /// 1 while stiction holds the shaft.
    pub shaft_stuck: u8,
    /// Heave displacement.
    pub heave_m: f64,
    /// Surge displacement.
    pub surge_m: f64,
    /// Generated energy since t = 0.
    pub generated_energy_j: f64,
    /// Joint coordinates of the mechanism (link poses follow from them and the URDF).
    pub joints: JointValues,
}

/// Column names of [`Sample`], in order.
pub const SAMPLE_COLUMNS: [&str; 28] = [
    "time_s",
    "wave_elevation_m",
    "buoy_position_m",
    "buoy_velocity_m_s",
    "flywheel_speed_rad_s",
    "input_speed_rad_s",
    "clutch_engaged",
    "brake_torque_n_m",
    "pto_force_n",
    "excitation_force_n",
    "radiation_force_n",
    "generated_power_w",
    "clutch_direction",
    "hydrostatic_force_n",
    "drag_force_n",
    "friction_force_n",
    "clutch_torque_n_m",
    "flywheel_angle_rad",
    "shaft_stuck",
    "heave_m",
    "surge_m",
    "generated_energy_j",
    "frame_tilt_rad",
    "pinion_up_angle_rad",
    "pinion_down_angle_rad",
    "drive_gear_up_angle_rad",
    "drive_gear_down_angle_rad",
    "output_angle_rad",
];

impl Sample {
    /// The values in [`SAMPLE_COLUMNS`] order.
    pub fn values(&self) -> [f64; 28] {
        [
            self.time_s,
            self.wave_elevation_m,
            self.buoy_position_m,
            self.buoy_velocity_m_s,
            self.flywheel_speed_rad_s,
            self.input_speed_rad_s,
            f64::from(self.clutch_engaged),
            self.brake_torque_n_m,
            self.pto_force_n,
            self.excitation_force_n,
            self.radiation_force_n,
            self.generated_power_w,
            f64::from(self.clutch_direction),
            self.hydrostatic_force_n,
            self.drag_force_n,
            self.friction_force_n,
            self.clutch_torque_n_m,
            self.flywheel_angle_rad,
            f64::from(self.shaft_stuck),
            self.heave_m,
            self.surge_m,
            self.generated_energy_j,
            self.joints.tilt_rad,
            self.joints.pinion_up_rad,
            self.joints.pinion_down_rad,
            self.joints.drive_gear_up_rad,
            self.joints.drive_gear_down_rad,
            self.joints.output_rad,
        ]
    }

    /// Rebuilds a sample from a row of values in [`SAMPLE_COLUMNS`] order.
    pub fn from_values(v: &[f64; 28]) -> Self {
        Sample {
            time_s: v[0],
            wave_elevation_m: v[1],
            buoy_position_m: v[2],
            buoy_velocity_m_s: v[3],
            flywheel_speed_rad_s: v[4],
            input_speed_rad_s: v[5],
            clutch_engaged: u8::from(v[6] != 0.0),
            brake_torque_n_m: v[7],
            pto_force_n: v[8],
            excitation_force_n: v[9],
            radiation_force_n: v[10],
            generated_power_w: v[11],
            clutch_direction: v[12].signum() as i8 * i8::from(v[12] != 0.0),
            hydrostatic_force_n: v[13],
            drag_force_n: v[14],
            friction_force_n: v[15],
            clutch_torque_n_m: v[16],
            flywheel_angle_rad: v[17],
            shaft_stuck: u8::from(v[18] != 0.0),
            heave_m: v[19],
            surge_m: v[20],
            generated_energy_j: v[21],
            joints: JointValues {
                tilt_rad: v[22],
                shaft_m: v[2],
                pinion_up_rad: v[23],
                pinion_down_rad: v[24],
                drive_gear_up_rad: v[25],
                drive_gear_down_rad: v[26],
                output_rad: v[27],
            },
        }
    }
}

/// Receives samples while a run goes on. Returning `false` stops the run.
pub trait Observer {
    /// A new sample.
    fn sample(&mut self, _sample: &Sample) -> bool {
        true
    }
}

/// An observer that keeps nothing.
pub struct NoObserver;
impl Observer for NoObserver {}

/// The result of a run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// Figures.
    pub summary: Summary,
    /// Timeseries at the output interval.
    pub samples: Vec<Sample>,
    /// Description of the hydrodynamic database used.
    pub hydro_source: String,
    /// Radiation model description (orders, fit errors).
    pub radiation: RadiationInfo,
    /// Mesh forces, clutch torques, backlash gaps and actuator effort at each sample
    /// (multibody model; empty for the lumped model).
    pub mechanism: Vec<crate::multibody::MechanismState>,
}

/// What radiation model a run used.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RadiationInfo {
    /// `memory`, `constant` or `none`.
    pub kind: String,
    /// Heave state-space order (memory).
    pub heave_order: usize,
    /// Surge state-space order (memory).
    pub surge_order: usize,
    /// Worst fit error of the heave model.
    pub heave_fit_error: f64,
    /// Worst fit error of the surge model.
    pub surge_fit_error: f64,
    /// Frequency of constant coefficients.
    pub constant_omega_rad_s: Option<f64>,
}

/// The default database folder, used when a scenario names none.
pub fn default_database() -> PathBuf {
    PathBuf::from(crate::builtin::HYDRO_DATABASE)
}

/// The wave field a scenario describes.
pub fn wave_field(scn: &Scenario) -> Result<WaveField> {
    let depth = scn.water.depth_m.metres();
    let g = scn.water.gravity_m_s2;
    let ramp = scn.simulation.ramp_s;
    Ok(match &scn.wave {
        scenario::Wave::Still => WaveField::still(depth, g),
        scenario::Wave::Regular {
            height_m,
            frequency_rad_s,
        } => WaveField::regular(*height_m, *frequency_rad_s, depth, g, ramp)?,
        scenario::Wave::Irregular {
            spectrum,
            omega_min_rad_s,
            omega_max_rad_s,
            components,
            seed,
        } => {
            let spec = match *spectrum {
                scenario::SpectrumSpec::PiersonMoskowitzWind { wind_speed_m_s } => {
                    waves::Spectrum::PiersonMoskowitzWind { wind_speed_m_s }
                }
                scenario::SpectrumSpec::PiersonMoskowitz {
                    significant_height_m,
                    peak_period_s,
                } => waves::Spectrum::PiersonMoskowitz {
                    significant_height_m,
                    peak_period_s,
                },
                scenario::SpectrumSpec::Jonswap {
                    significant_height_m,
                    peak_period_s,
                    gamma,
                } => waves::Spectrum::Jonswap {
                    significant_height_m,
                    peak_period_s,
                    gamma,
                },
            };
            let band = waves::Band {
                omega_min_rad_s: *omega_min_rad_s,
                omega_max_rad_s: *omega_max_rad_s,
                components: *components,
            };
            WaveField::from_spectrum(&spec, band, depth, g, ramp, *seed)?
        }
        scenario::Wave::Measured { elevation_csv } => {
            let (t, eta) = read_elevation_csv(elevation_csv)?;
            WaveField::from_measured(&t, &eta, depth, g, ramp)?
        }
    })
}

/// Reads a measured elevation record: a header line, then `time_s,elevation_m` rows.
fn read_elevation_csv(path: &Path) -> Result<(Vec<f64>, Vec<f64>)> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        RunError::Scenario(ScenarioError::Invalid {
            origin: path.display().to_string(),
            line: None,
            key: "wave.elevation_csv".into(),
            set: None,
            message: format!("cannot read the elevation record: {e}"),
        })
    })?;
    let mut t = Vec::new();
    let mut eta = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || (n == 0 && line.contains("time")) {
            continue;
        }
        let mut it = line.split(',').map(str::trim);
        let parse = |s: Option<&str>| {
            s.and_then(|x| x.parse::<f64>().ok())
                .filter(|x| x.is_finite())
        };
        match (parse(it.next()), parse(it.next())) {
            (Some(a), Some(b)) => {
                t.push(a);
                eta.push(b);
            }
            _ => {
                return Err(RunError::Scenario(ScenarioError::Invalid {
                    origin: path.display().to_string(),
                    line: Some(n + 1),
                    key: "wave.elevation_csv".into(),
                    set: None,
                    message: format!("expected `time_s,elevation_m` numbers, found {line:?}"),
                }))
            }
        }
    }
    Ok((t, eta))
}

/// The frequency constant radiation coefficients are taken at: the regular wave's, the
/// spectrum's peak, or (still water) the buoy's undamped natural frequency in heave.
fn constant_frequency(scn: &Scenario, db: &HydroDatabase, field: &WaveField) -> Result<f64> {
    match &scn.wave {
        scenario::Wave::Regular {
            frequency_rad_s, ..
        } => Ok(*frequency_rad_s),
        scenario::Wave::Still => {
            let s = db.hydrostatic_stiffness[(1, 1)];
            let mut w = (s / scn.buoy.mass_kg)
                .sqrt()
                .clamp(db.omega_min(), db.omega_max());
            for _ in 0..50 {
                let a = db.mode_at(Dof::Heave, w)?.added_mass;
                w = (s / (scn.buoy.mass_kg + a))
                    .sqrt()
                    .clamp(db.omega_min(), db.omega_max());
            }
            Ok(w)
        }
        _ => {
            let peak = field
                .components
                .iter()
                .max_by(|a, b| a.amplitude_m.total_cmp(&b.amplitude_m))
                .map(|c| c.omega_rad_s)
                .unwrap_or(1.0);
            Ok(peak)
        }
    }
}

/// The PTO a scenario describes.
pub fn pto_model(scn: &Scenario) -> PtoModel {
    let p = &scn.pto;
    if !p.enabled {
        return PtoModel::None;
    }
    if let Some(c) = p.linear_damping_n_s_m {
        return PtoModel::LinearDamper { damping_n_s_m: c };
    }
    PtoModel::Brmc(Brmc {
        pinion_radius_m: p.pinion_radius_m,
        gear_ratio: p.gear_ratio,
        flywheel_inertia_kg_m2: p.flywheel_inertia_kg_m2,
        brake: BrakeLaw {
            breakaway_torque_n_m: p.brake.breakaway_torque_n_m,
            coulomb_torque_n_m: p.brake.coulomb_torque_n_m,
            velocity_coefficient_s_rad: p.brake.velocity_coefficient_s_rad,
            load_coefficient_n_m_s_rad: p.load_coefficient,
        },
        friction: ShaftFriction {
            breakaway_force_n: p.friction.breakaway_force_n,
            coulomb_force_n: p.friction.coulomb_force_n,
            velocity_coefficient_s_m: p.friction.velocity_coefficient_s_m,
            viscous_coefficient_n_s_m: p.friction.viscous_coefficient_n_s_m,
        },
    })
}

/// Everything a model needs, built from a scenario.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The scenario.
    pub scenario: Scenario,
    /// The database (resolved by draft).
    pub database: HydroDatabase,
    /// The wave.
    pub wave: WaveField,
    /// The force element.
    pub hydro: BuoyHydro,
    /// Radiation description.
    pub radiation: RadiationInfo,
}

/// Resolves the database and builds the wave and the force element of a scenario.
pub fn setup(scn: &Scenario) -> Result<Setup> {
    let draft_m = scn.draft_m()?;
    let db_path = scn
        .buoy
        .hydro_database
        .clone()
        .unwrap_or_else(default_database);
    let query = BuoyQuery {
        radius_m: scn.buoy.radius_m,
        draft_m,
        depth_m: scn.water.depth_m.metres(),
        density_kg_m3: scn.water.density_kg_m3,
    };
    let database = hydro::resolve(&db_path, &query)?;
    let wave = wave_field(scn)?;
    let radiation_choice = match scn.hydro.radiation {
        scenario::Radiation::Memory => RadiationChoice::Memory {
            tolerance: memory::DEFAULT_TOLERANCE,
        },
        scenario::Radiation::Constant => RadiationChoice::Constant {
            omega_rad_s: constant_frequency(scn, &database, &wave)?,
        },
    };
    let config = HydroConfig {
        radius_m: scn.buoy.radius_m,
        mass_kg: scn.buoy.mass_kg,
        density_kg_m3: scn.water.density_kg_m3,
        gravity_m_s2: scn.water.gravity_m_s2,
        radiation: radiation_choice,
        hydrostatics: match scn.hydro.hydrostatics {
            scenario::Hydrostatics::Linear => HydrostaticChoice::Linear,
            scenario::Hydrostatics::SphereCap => HydrostaticChoice::SphereCap,
        },
        drag_coefficient: scn.buoy.drag_coefficient,
    };
    let hydro = BuoyHydro::new(&database, &wave, config)?;
    let radiation = match &hydro.radiation {
        hydro::force::Radiation::None => RadiationInfo {
            kind: "none".into(),
            ..Default::default()
        },
        hydro::force::Radiation::Constant { .. } => RadiationInfo {
            kind: "constant".into(),
            constant_omega_rad_s: match radiation_choice {
                RadiationChoice::Constant { omega_rad_s } => Some(omega_rad_s),
                _ => None,
            },
            ..Default::default()
        },
        hydro::force::Radiation::Memory { models, .. } => RadiationInfo {
            kind: "memory".into(),
            surge_order: models[0].order,
            heave_order: models[1].order,
            surge_fit_error: models[0].fit_error.worst(),
            heave_fit_error: models[1].fit_error.worst(),
            constant_omega_rad_s: None,
        },
    };
    Ok(Setup {
        scenario: scn.clone(),
        database,
        wave,
        hydro,
        radiation,
    })
}

/// Steps in the steady-state window. For a regular wave the window is shortened to a
/// whole number of wave periods (at least one), so that mean powers carry no part-cycle
/// bias; otherwise it is `simulation.window_s`.
pub fn window_steps(scn: &Scenario) -> u64 {
    let dt = scn.simulation.dt_s;
    let mut window = scn.simulation.window_s;
    if let scenario::Wave::Regular {
        frequency_rad_s, ..
    } = scn.wave
    {
        let period = 2.0 * std::f64::consts::PI / frequency_rad_s;
        let n = (window / period).floor().max(1.0);
        if n * period <= scn.simulation.duration_s {
            window = n * period;
        }
    }
    (window / dt).round() as u64
}

/// Window accumulators.
#[derive(Debug, Default)]
struct Window {
    started: bool,
    start_s: f64,
    y_start: Vec<f64>,
    min_l: f64,
    max_l: f64,
    engaged_s: f64,
    engagements0: u64,
    sticks0: u64,
}

/// Runs the lumped model of a scenario.
pub fn run_lumped(scn: &Scenario, observer: &mut dyn Observer) -> Result<RunOutput> {
    let setup = setup(scn)?;
    run_lumped_setup(&setup, observer)
}

/// Runs the lumped model on a prepared setup.
pub fn run_lumped_setup(setup: &Setup, observer: &mut dyn Observer) -> Result<RunOutput> {
    let scn = &setup.scenario;
    let wall = Instant::now();
    let model = LumpedModel::new(
        setup.hydro.clone(),
        pto_model(scn),
        scn.buoy.mass_kg,
        scn.frame.tilt_deg.to_radians(),
    );
    let dt = scn.simulation.dt_s;
    model.check_dt(dt)?;
    let mut integ = Integrator::new(&model);
    let mut state = model.initial_state(scn.buoy.initial_position_m, scn.buoy.initial_velocity_m_s);
    let e0 = model.stored_energy_j(&state);
    let n_steps = (scn.simulation.duration_s / dt).round() as u64;
    let stride = ((scn.simulation.output_interval_s / dt).round() as u64).max(1);
    let window_start_step = n_steps.saturating_sub(window_steps(scn));
    let mut samples = Vec::with_capacity((n_steps / stride + 1) as usize);
    let mut win = Window::default();
    let (r_p, k_g) = (scn.pto.pinion_radius_m, scn.pto.gear_ratio);
    let emit = |state: &State, model: &LumpedModel, samples: &mut Vec<Sample>| -> Sample {
        let s = make_sample(model, state, r_p, k_g);
        samples.push(s);
        s
    };
    let first = emit(&state, &model, &mut samples);
    if !observer.sample(&first) {
        return Err(RunError::Interrupted(0.0));
    }
    for k in 0..n_steps {
        if k == window_start_step {
            win.started = true;
            win.start_s = state.t_s;
            win.y_start = state.y.clone();
            win.min_l = state.position_m();
            win.max_l = state.position_m();
            win.engagements0 = integ.counters.engagements;
            win.sticks0 = integ.counters.sticks;
        }
        integ.step(&model, &mut state, dt)?;
        // Keep the clock on the grid.
        state.t_s = (k + 1) as f64 * dt;
        if win.started {
            win.min_l = win.min_l.min(state.position_m());
            win.max_l = win.max_l.max(state.position_m());
            if matches!(state.mode.clutch, Clutch::Engaged(_)) {
                win.engaged_s += dt;
            }
        }
        if (k + 1) % stride == 0 {
            let s = emit(&state, &model, &mut samples);
            if !observer.sample(&s) {
                return Err(RunError::Interrupted(state.t_s));
            }
        }
    }
    let summary = summarise(
        setup,
        &model,
        &state,
        &win,
        e0,
        &integ,
        wall.elapsed().as_secs_f64(),
    )?;
    Ok(RunOutput {
        summary,
        samples,
        hydro_source: setup.database.source.clone(),
        radiation: setup.radiation.clone(),
        mechanism: Vec::new(),
    })
}

fn make_sample(
    model: &LumpedModel,
    state: &State,
    pinion_radius_m: f64,
    gear_ratio: f64,
) -> Sample {
    let mut dy = vec![0.0; state.y.len()];
    let f = model.derivative(state.t_s, &state.y, state.mode, &mut dy);
    let (heave, surge) = model.heave_surge_m(state.position_m());
    let (input, dir) = match &model.pto {
        PtoModel::Brmc(b) => (
            b.imposed_speed_rad_s(state.velocity_m_s()),
            match state.mode.clutch {
                Clutch::Engaged(d) => d,
                Clutch::Free => 0,
            },
        ),
        _ => (0.0, 0),
    };
    let fly = state.flywheel_speed_rad_s();
    Sample {
        time_s: state.t_s,
        wave_elevation_m: model.hydro.wave().elevation_m(0.0, state.t_s),
        buoy_position_m: state.position_m(),
        buoy_velocity_m_s: state.velocity_m_s(),
        flywheel_speed_rad_s: fly,
        input_speed_rad_s: input,
        clutch_engaged: u8::from(dir != 0),
        clutch_direction: dir,
        brake_torque_n_m: f.brake_torque_n_m,
        pto_force_n: f.pto_n(),
        excitation_force_n: f.excitation_n,
        radiation_force_n: f.radiation_n,
        generated_power_w: dy[idx::E_BRAKE],
        hydrostatic_force_n: f.hydrostatic_n,
        drag_force_n: f.drag_n,
        friction_force_n: f.friction_n,
        clutch_torque_n_m: f.clutch_torque_n_m,
        flywheel_angle_rad: state.flywheel_angle_rad(),
        shaft_stuck: u8::from(state.mode.stuck),
        heave_m: heave,
        surge_m: surge,
        generated_energy_j: state.y[idx::E_BRAKE],
        joints: JointValues::rigid(
            model.tilt_rad,
            state.position_m(),
            state.flywheel_angle_rad(),
            pinion_radius_m,
            gear_ratio,
        ),
    }
}

fn summarise(
    setup: &Setup,
    model: &LumpedModel,
    state: &State,
    win: &Window,
    e0: f64,
    integ: &Integrator,
    wall_time_s: f64,
) -> Result<Summary> {
    let scn = &setup.scenario;
    let y = &state.y;
    let audit = EnergyAudit {
        excitation_work_j: y[idx::W_EXCITATION],
        brake_j: y[idx::E_BRAKE],
        friction_j: y[idx::E_FRICTION],
        radiated_j: y[idx::E_RADIATED],
        drag_j: y[idx::E_DRAG],
        coupling_j: 0.0,
        stored_change_j: model.stored_energy_j(state) - e0,
        control_work_j: 0.0,
        residual_j: 0.0,
        residual_fraction: 0.0,
    }
    .close(e0);
    if audit.residual_fraction > energy::AUDIT_FAIL_FRACTION {
        return Err(RunError::Audit {
            residual_j: audit.residual_j,
            fraction: audit.residual_fraction,
        });
    }
    let t_w = (state.t_s - win.start_s).max(f64::MIN_POSITIVE);
    let d = |i: usize| y[i] - win.y_start.get(i).copied().unwrap_or(0.0);
    let generated = d(idx::E_BRAKE);
    let p_g = generated / t_w;
    let p_a = (d(idx::W_EXCITATION) - d(idx::E_RADIATED)) / t_w;
    let rho = scn.water.density_kg_m3;
    let p_w = setup.wave.energy_flux_w_per_m(rho);
    let p_c = p_w * 2.0 * scn.buoy.radius_m;
    let wave_amp = match &scn.wave {
        scenario::Wave::Regular { height_m, .. } => height_m / 2.0,
        scenario::Wave::Still => 0.0,
        _ => setup.wave.significant_height_m() / 2.0,
    };
    let buoy_amp = 0.5 * (win.max_l - win.min_l);
    Ok(Summary {
        model: "lumped".into(),
        sim_time_s: state.t_s,
        wall_time_s,
        steps: integ.counters.steps,
        events: integ.counters.events,
        window_start_s: win.start_s,
        window_end_s: state.t_s,
        generated_energy_j: generated,
        mean_generated_power_w: p_g,
        mean_load_power_w: d(idx::E_LOAD) / t_w,
        mean_absorbed_power_w: p_a,
        wave_power_w_per_m: p_w,
        available_power_w: p_c,
        capture_width_ratio: energy::ratio(p_a, p_c),
        pto_efficiency: energy::ratio(p_g, p_a),
        overall_efficiency: energy::ratio(p_g, p_c),
        heave_efficiency: energy::ratio(p_g, 0.5 * p_c),
        wave_amplitude_m: wave_amp,
        buoy_amplitude_m: buoy_amp,
        amplitude_ratio: energy::ratio(buoy_amp, wave_amp),
        flywheel_mean_speed_rad_s: d(idx::FLYWHEEL_ANGLE) / t_w,
        clutch_engaged_fraction: win.engaged_s / t_w,
        clutch_engagements: integ.counters.engagements - win.engagements0,
        stiction_events: integ.counters.sticks - win.sticks0,
        energy_audit: audit,
        multibody: None,
        complete: true,
    })
}

/// The figures of a run that stopped before its end (interrupted), from its output
/// samples so far: the window is the scenario's window length ending at the last sample
/// (or all of it, when shorter). Energies that the samples carry exactly (generated
/// energy, flywheel angle) are exact; the absorbed power is the trapezoidal integral of
/// (excitation + radiation force) × velocity over the samples, the load power that of
/// R_u θ̇²; counts of engagements and
/// sticks are of the sampled flags. The energy audit is not closed (all zero), and
/// `complete` is false. `wall_time_s` is left 0 for the caller to fill.
pub fn partial_summary(
    scn: &Scenario,
    wave: &WaveField,
    model: &str,
    samples: &[Sample],
) -> Summary {
    let mut summary = Summary {
        model: model.into(),
        complete: false,
        ..Summary::default()
    };
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return summary;
    };
    let window_s = window_steps(scn) as f64 * scn.simulation.dt_s;
    let start_s = (last.time_s - window_s).max(first.time_s);
    let i0 = samples.partition_point(|s| s.time_s < start_s - 1e-9);
    let w = &samples[i0.min(samples.len() - 1)..];
    let s0 = &w[0];
    let t_w = (last.time_s - s0.time_s).max(f64::MIN_POSITIVE);
    let absorbed_j: f64 = w
        .windows(2)
        .map(|p| {
            let f = |s: &Sample| (s.excitation_force_n + s.radiation_force_n) * s.buoy_velocity_m_s;
            0.5 * (f(&p[0]) + f(&p[1])) * (p[1].time_s - p[0].time_s)
        })
        .sum();
    let r_u = scn.pto.load_coefficient;
    let load_j: f64 = w
        .windows(2)
        .map(|p| {
            let f = |s: &Sample| r_u * s.flywheel_speed_rad_s * s.flywheel_speed_rad_s;
            0.5 * (f(&p[0]) + f(&p[1])) * (p[1].time_s - p[0].time_s)
        })
        .sum();
    let (lo, hi) = w
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
            (lo.min(s.buoy_position_m), hi.max(s.buoy_position_m))
        });
    let rises = |flag: fn(&Sample) -> bool| {
        w.windows(2).filter(|p| !flag(&p[0]) && flag(&p[1])).count() as u64
    };
    let generated = last.generated_energy_j - s0.generated_energy_j;
    let p_g = generated / t_w;
    let p_a = absorbed_j / t_w;
    let p_w = wave.energy_flux_w_per_m(scn.water.density_kg_m3);
    let p_c = p_w * 2.0 * scn.buoy.radius_m;
    let wave_amp = match &scn.wave {
        scenario::Wave::Regular { height_m, .. } => height_m / 2.0,
        scenario::Wave::Still => 0.0,
        _ => wave.significant_height_m() / 2.0,
    };
    let buoy_amp = 0.5 * (hi - lo);
    let engaged = w.iter().filter(|s| s.clutch_engaged != 0).count() as f64;
    summary.sim_time_s = last.time_s;
    summary.steps = (last.time_s / scn.simulation.dt_s).round() as u64;
    summary.window_start_s = s0.time_s;
    summary.window_end_s = last.time_s;
    summary.generated_energy_j = generated;
    summary.mean_generated_power_w = p_g;
    summary.mean_load_power_w = load_j / t_w;
    summary.mean_absorbed_power_w = p_a;
    summary.wave_power_w_per_m = p_w;
    summary.available_power_w = p_c;
    summary.capture_width_ratio = energy::ratio(p_a, p_c);
    summary.pto_efficiency = energy::ratio(p_g, p_a);
    summary.overall_efficiency = energy::ratio(p_g, p_c);
    summary.heave_efficiency = energy::ratio(p_g, 0.5 * p_c);
    summary.wave_amplitude_m = wave_amp;
    summary.buoy_amplitude_m = buoy_amp;
    summary.amplitude_ratio = energy::ratio(buoy_amp, wave_amp);
    summary.flywheel_mean_speed_rad_s = (last.flywheel_angle_rad - s0.flywheel_angle_rad) / t_w;
    summary.clutch_engaged_fraction = engaged / w.len() as f64;
    summary.clutch_engagements = rises(|s| s.clutch_engaged != 0);
    summary.stiction_events = rises(|s| s.shaft_stuck != 0);
    summary
}
