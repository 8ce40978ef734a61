//! A scenario through the multibody model, to the same samples and summary as the
//! lumped model, plus the mechanism's own figures.

use std::time::Instant;

use crate::energy::{self, EnergyAudit, MultibodyFigures, Summary};
use crate::mechanism::{default_urdf, Mechanism};
use crate::pose::JointValues;
use crate::run::{self, Observer, RunError, RunOutput, Sample, Setup};
use crate::scenario::{self, Scenario};

use super::{CouplingParams, MechanismState, MultibodyError, MultibodyModel, TiltProfile};

impl From<MultibodyError> for RunError {
    fn from(e: MultibodyError) -> Self {
        match e {
            MultibodyError::Mechanism(m) => RunError::Mechanism(m.to_string()),
            MultibodyError::Parameter(p) => RunError::Mechanism(p),
            MultibodyError::Unstable { time_s, what } => {
                RunError::Integration(crate::lumped::LumpedError::Unstable {
                    time_s,
                    what,
                    dt_s: CouplingParams::default().dt_s,
                })
            }
        }
    }
}

/// The tilt profile of a scenario.
pub fn tilt_profile(scn: &Scenario) -> TiltProfile {
    let f = &scn.frame;
    match f.tilt_final_deg {
        Some(end) => TiltProfile {
            start_rad: f.tilt_deg.to_radians(),
            end_rad: end.to_radians(),
            ramp_start_s: f.tilt_ramp_start_s,
            ramp_end_s: f.tilt_ramp_end_s,
        },
        None => TiltProfile::constant(f.tilt_deg.to_radians()),
    }
}

/// Builds the multibody model of a prepared setup.
pub fn build(setup: &Setup, params: CouplingParams) -> Result<MultibodyModel, RunError> {
    let scn = &setup.scenario;
    let brmc =
        match run::pto_model(scn) {
            crate::lumped::PtoModel::Brmc(b) => b,
            crate::lumped::PtoModel::None => return Err(RunError::Mechanism(
                "pto.enabled = false: the multibody model is the mechanism; run the lumped model \
                 for a buoy without its power take-off"
                    .into(),
            )),
            crate::lumped::PtoModel::LinearDamper { .. } => {
                return Err(RunError::Mechanism(
                    "pto.linear_damping_n_s_m: the multibody model has the rack, clutches and \
                 flywheel, not an ideal damper; run the lumped model"
                        .into(),
                ))
            }
        };
    let path = scn.frame.urdf.clone().unwrap_or_else(default_urdf);
    let mut mech = Mechanism::load(&path).map_err(|e| RunError::Mechanism(e.to_string()))?;
    mech.adapt(
        scn.buoy.mass_kg,
        scn.pto.flywheel_inertia_kg_m2,
        scn.buoy.radius_m,
        scn.draft_m()?,
    );
    let params = CouplingParams {
        backlash_m: scn.pto.backlash_m,
        ..params
    };
    let mut model = MultibodyModel::new(
        mech,
        setup.hydro.clone(),
        brmc,
        scn.buoy.mass_kg,
        tilt_profile(scn),
        params,
    )?;
    model.set_initial(scn.buoy.initial_position_m, scn.buoy.initial_velocity_m_s);
    Ok(model)
}

fn sample(model: &mut MultibodyModel, setup: &Setup, generated_j: f64) -> (Sample, MechanismState) {
    let (q, u) = model.joint_state();
    let st = model.last;
    let brmc_ratio = setup.scenario.pto.gear_ratio / setup.scenario.pto.pinion_radius_m;
    let disp = model.buoy_displacement();
    let clutch = if st.clutch_torque_n_m[0] > 0.0 {
        1
    } else if st.clutch_torque_n_m[1] > 0.0 {
        -1
    } else {
        0
    };
    let w = u[5];
    let brake = setup.scenario.pto.brake.breakaway_torque_n_m;
    let _ = brake;
    let s = Sample {
        time_s: model.t_s,
        wave_elevation_m: model.hydro().wave().elevation_m(0.0, model.t_s),
        buoy_position_m: q[0],
        buoy_velocity_m_s: u[0],
        flywheel_speed_rad_s: w,
        input_speed_rad_s: brmc_ratio * u[0].abs(),
        clutch_engaged: u8::from(clutch != 0),
        brake_torque_n_m: 0.0,
        pto_force_n: -(st.mesh_force_n[0] + st.mesh_force_n[1]),
        excitation_force_n: 0.0,
        radiation_force_n: 0.0,
        generated_power_w: 0.0,
        clutch_direction: clutch,
        hydrostatic_force_n: 0.0,
        drag_force_n: 0.0,
        friction_force_n: 0.0,
        clutch_torque_n_m: st.clutch_torque_n_m[0] + st.clutch_torque_n_m[1],
        flywheel_angle_rad: q[5],
        shaft_stuck: 0,
        heave_m: disp.z,
        surge_m: disp.x,
        generated_energy_j: generated_j,
        joints: JointValues {
            tilt_rad: st.tilt_rad,
            shaft_m: q[0],
            pinion_up_rad: q[1],
            pinion_down_rad: q[2],
            drive_gear_up_rad: q[3],
            drive_gear_down_rad: q[4],
            output_rad: q[5],
        },
    };
    let mut s = s;
    model.fill_forces(&mut s);
    (s, st)
}

/// Runs the multibody model of a scenario.
pub fn run_multibody(scn: &Scenario, observer: &mut dyn Observer) -> Result<RunOutput, RunError> {
    let setup = run::setup(scn)?;
    run_multibody_setup(&setup, CouplingParams::default(), observer)
}

/// Runs the multibody model on a prepared setup.
pub fn run_multibody_setup(
    setup: &Setup,
    params: CouplingParams,
    observer: &mut dyn Observer,
) -> Result<RunOutput, RunError> {
    let wall = Instant::now();
    let scn = &setup.scenario;
    let mut model = build(setup, params)?;
    let dt = model.params().dt_s;
    let n_steps = (scn.simulation.duration_s / dt).round() as u64;
    let stride = ((scn.simulation.output_interval_s / dt).round() as u64).max(1);
    let window_steps = (run::window_steps(scn) as f64 * scn.simulation.dt_s / dt).round() as u64;
    let window_start = n_steps.saturating_sub(window_steps);
    let e0 = model.stored_energy_j();
    let mut samples = Vec::with_capacity((n_steps / stride + 1) as usize);
    let mut mech = Vec::with_capacity(samples.capacity());
    let (s0, m0) = sample(&mut model, setup, 0.0);
    samples.push(s0);
    mech.push(m0);
    if !observer.sample(&s0) {
        return Err(RunError::Interrupted(0.0));
    }
    let mut win_e = model.energies;
    let mut win_t = 0.0;
    let mut win_angle = 0.0;
    let (mut lmin, mut lmax) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut engaged_steps = 0u64;
    let mut impacts0 = 0;
    let mut figures = MultibodyFigures {
        dt_s: dt,
        ..Default::default()
    };
    for k in 0..n_steps {
        if k == window_start {
            win_e = model.energies;
            win_t = model.t_s;
            win_angle = model.joint_state().0[5];
            impacts0 = model.impacts;
        }
        model.step()?;
        model.t_s = (k + 1) as f64 * dt;
        if k >= window_start {
            let (q, _) = model.joint_state();
            lmin = lmin.min(q[0]);
            lmax = lmax.max(q[0]);
            let st = model.last;
            if st.clutch_torque_n_m.iter().any(|t| *t > 0.0) {
                engaged_steps += 1;
            }
            figures.peak_rack_mesh_force_n = figures
                .peak_rack_mesh_force_n
                .max(st.mesh_force_n[0].abs())
                .max(st.mesh_force_n[1].abs());
            figures.peak_gear_mesh_force_n = figures
                .peak_gear_mesh_force_n
                .max(st.mesh_force_n[2].abs())
                .max(st.mesh_force_n[3].abs());
            figures.peak_clutch_torque_n_m = figures
                .peak_clutch_torque_n_m
                .max(st.clutch_torque_n_m[0])
                .max(st.clutch_torque_n_m[1]);
            figures.peak_actuator_torque_n_m = figures
                .peak_actuator_torque_n_m
                .max(st.actuator_torque_n_m.abs());
        }
        if (k + 1) % stride == 0 {
            let generated = model.energies.brake_j;
            let (s, m) = sample(&mut model, setup, generated);
            samples.push(s);
            mech.push(m);
            if !observer.sample(&s) {
                return Err(RunError::Interrupted(model.t_s));
            }
        }
    }
    let en = model.energies;
    let audit = EnergyAudit {
        excitation_work_j: en.excitation_j,
        brake_j: en.brake_j,
        friction_j: en.friction_j,
        radiated_j: en.radiated_j,
        drag_j: en.drag_j,
        coupling_j: en.coupling_damping_j,
        stored_change_j: model.stored_energy_j() - e0,
        control_work_j: en.actuator_j,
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
    let t_w = (model.t_s - win_t).max(f64::MIN_POSITIVE);
    let generated = en.brake_j - win_e.brake_j;
    let p_g = generated / t_w;
    let p_a = ((en.excitation_j - win_e.excitation_j) - (en.radiated_j - win_e.radiated_j)) / t_w;
    let p_w = setup.wave.energy_flux_w_per_m(scn.water.density_kg_m3);
    let p_c = p_w * 2.0 * scn.buoy.radius_m;
    let wave_amp = match &scn.wave {
        scenario::Wave::Regular { height_m, .. } => height_m / 2.0,
        scenario::Wave::Still => 0.0,
        _ => setup.wave.significant_height_m() / 2.0,
    };
    let buoy_amp = 0.5 * (lmax - lmin).max(0.0);
    figures.mesh_impacts = model.impacts - impacts0;
    figures.coupling_loss_j = en.coupling_damping_j - win_e.coupling_damping_j;
    let angle_end = model.joint_state().0[5];
    let summary = Summary {
        model: "multibody".into(),
        sim_time_s: model.t_s,
        wall_time_s: wall.elapsed().as_secs_f64(),
        steps: n_steps,
        events: 0,
        window_start_s: win_t,
        window_end_s: model.t_s,
        generated_energy_j: generated,
        mean_generated_power_w: p_g,
        mean_load_power_w: (en.load_j - win_e.load_j) / t_w,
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
        flywheel_mean_speed_rad_s: (angle_end - win_angle) / t_w,
        clutch_engaged_fraction: engaged_steps as f64 * dt / t_w,
        clutch_engagements: 0,
        stiction_events: 0,
        energy_audit: audit,
        multibody: Some(figures),
        complete: true,
    };
    Ok(RunOutput {
        summary,
        samples,
        hydro_source: setup.database.source.clone(),
        radiation: setup.radiation.clone(),
        mechanism: mech,
    })
}
