//! The twin follows a stand-in rig: the lumped model with parameters that differ from the
//! twin's (the brake's load coefficient 30 % off), on the study's irregular PM sea, its
//! sensors' noise added here; a fault (the clutch drag tripled) injected mid-run by this
//! test's own loop.

use twin::follow::{Channel, FollowConfig, Follower, Measured, Row};
use twin::lumped::{Lumped, Parameter};
use twin::model::Model;
use twin::scenario::Scenario;

const SCENARIO: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../assets/scenarios/follow/pm-rig.toml"
);

/// The twin's scenario: the study's PM sea without the inertia controller, at a 20 ms
/// step.
fn scenario(duration_s: f64) -> Scenario {
    Scenario::load(
        std::path::Path::new(SCENARIO),
        &[
            format!("simulation.duration_s={duration_s}"),
            format!("simulation.window_s={}", duration_s.min(100.0)),
        ],
    )
    .expect("scenario")
}

/// SplitMix64 → standard normal (Box–Muller), seeded.
struct Noise(u64);
impl Noise {
    fn next_u01(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.next_u01(), self.next_u01());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

/// The rig's true state at a step.
#[derive(Debug, Clone, Copy)]
struct Truth {
    position_m: f64,
    velocity_m_s: f64,
    flywheel_rad_s: f64,
    excitation_n: f64,
    elevation_m: f64,
}

/// Runs the rig: its scenario with `load` and, from `fault_at_s`, the clutch drag
/// multiplied by `fault_factor`; returns the truth and the noisy samples.
fn rig(
    duration_s: f64,
    load: f64,
    fault: Option<(f64, f64)>,
    config: &FollowConfig,
) -> (Vec<Truth>, Vec<Measured>) {
    let scn = scenario(duration_s);
    let setup = twin::setup::setup(&scn).expect("setup");
    let mut m = Lumped::new(&setup).expect("rig");
    m.set_parameter(Parameter::LoadCoefficient, load).expect("load");
    let drag0 = m.parameter(Parameter::ClutchDrag).expect("drag");
    let mut noise = Noise(7);
    let sigma = |c: Channel| {
        config
            .channels
            .iter()
            .find(|x| x.channel == c)
            .map_or(0.0, |x| x.noise)
    };
    let (sp, sw, st) = (
        sigma(Channel::BuoyPosition),
        sigma(Channel::FlywheelSpeed),
        sigma(Channel::BrakeTorque),
    );
    let se = config.wave.noise_m;
    let mut truth = Vec::new();
    let mut meas = Vec::new();
    let n = (duration_s / m.dt_s()).round() as usize;
    let mut faulted = false;
    for _ in 0..n {
        if let Some((at, factor)) = fault {
            if !faulted && m.time_s() >= at {
                m.set_parameter(Parameter::ClutchDrag, drag0 * factor)
                    .expect("fault");
                faulted = true;
            }
        }
        m.step().expect("rig step");
        let s = m.sample();
        truth.push(Truth {
            position_m: s.buoy_position_m,
            velocity_m_s: s.buoy_velocity_m_s,
            flywheel_rad_s: s.flywheel_speed_rad_s,
            excitation_n: s.excitation_force_n,
            elevation_m: s.wave_elevation_m,
        });
        meas.push(Measured {
            time_s: s.time_s,
            channels: [
                Some(s.buoy_position_m + sp * noise.normal()),
                Some(s.flywheel_speed_rad_s + sw * noise.normal()),
                Some(s.brake_torque_n_m + st * noise.normal()),
            ],
            wave_elevation_m: Some(s.wave_elevation_m + se * noise.normal()),
        });
    }
    (truth, meas)
}

fn follow(duration_s: f64, config: FollowConfig, meas: &[Measured]) -> (Follower, Vec<Row>) {
    let scn = scenario(duration_s);
    let setup = twin::setup::setup(&scn).expect("setup");
    let mut f = Follower::new(&setup, config).expect("follower");
    let mut rows = Vec::new();
    for m in meas {
        rows.extend(f.push(*m).expect("push"));
    }
    rows.extend(f.finish().expect("finish"));
    (f, rows)
}

#[test]
fn explore() {
    let d: f64 = std::env::var("FOLLOW_D").ok().and_then(|s| s.parse().ok()).unwrap_or(120.0);
    let fault_at: f64 = std::env::var("FOLLOW_FAULT").ok().and_then(|s| s.parse().ok()).unwrap_or(1e9);
    let scn = scenario(d);
    let config = FollowConfig::defaults(&scn);
    let (truth, meas) = rig(d, 0.13, Some((fault_at, 3.0)), &config);
    let t0 = std::time::Instant::now();
    let (f, rows) = follow(d, config, &meas);
    eprintln!("wall {:?} for {} steps, {} sigma", t0.elapsed(), rows.len(), f.sigma_points());
    let s = f.summary();
    eprintln!("{}", serde_json::to_string(&s.innovations).unwrap());
    eprintln!("{}", serde_json::to_string(&s.parameters).unwrap());
    eprintln!("alarms {} wave fit {}", s.alarms.len(), s.wave_fit_rms_m);
    for a in &s.alarms {
        eprintln!("{}", serde_json::to_string(a).unwrap());
    }
    for w in &s.windows {
        eprintln!("W {:?} {:?} {:?} {:.2} / {:.2}", w.window_s, w.mean_nis, w.parameter, w.nis_reduction, w.directed_threshold);
    }
    let mut e = [0.0f64; 4];
    let mut cover = [0usize; 3];
    let mut n = 0;
    for r in rows.iter().filter(|r| r.time_s > 30.0) {
        let tr = truth[((r.time_s / 0.02).round() as usize).saturating_sub(1)];
        n += 1;
        e[0] += (r.excitation_force_n - tr.excitation_n).powi(2);
        e[1] += tr.excitation_n.powi(2);
        e[2] += (r.wave_elevation_m - tr.elevation_m).powi(2);
        e[3] += tr.elevation_m.powi(2);
        let tv = [tr.position_m, tr.velocity_m_s, tr.flywheel_rad_s];
        for k in 0..3 {
            if (r.state[k] - tv[k]).abs() <= 2.0 * r.state_sigma[k] {
                cover[k] += 1;
            }
        }
    }
    let mut bins = [(0usize, 0.0f64); 4];
    for r in rows.iter().filter(|r| r.time_s > 30.0) {
        if let Some(nu) = r.innovation[2] {
            let w = r.state[2];
            let b = if w < 0.05 { 0 } else if w < 1.0 { 1 } else if w < 5.0 { 2 } else { 3 };
            bins[b].0 += 1;
            bins[b].1 += nu * nu;
        }
    }
    eprintln!("torque innovation rms by speed bin <0.05, <1, <5, >5: {:?}", bins.map(|(n, s)| (n, (s / n.max(1) as f64).sqrt())));
    let n = n as f64;
    eprintln!(
        "exc err rms {:.2} of {:.2}; eta err {:.5} of {:.5}; coverage {:?}",
        (e[0] / n).sqrt(), (e[1] / n).sqrt(), (e[2] / n).sqrt(), (e[3] / n).sqrt(),
        cover.map(|c| c as f64 / n)
    );
    for r in rows.iter().step_by(1000) {
        let tr = truth[((r.time_s / 0.02).round() as usize).saturating_sub(1)];
        eprintln!(
            "t {:.1} F {:.1}±{:.1} pos {:.4}/{:.4}±{:.4} v {:.4}/{:.4}±{:.4} w {:.2}/{:.2}±{:.2} exc {:.1}/{:.1} eta {:.4}/{:.4} Ru {:.4} [{:.4},{:.4}]",
            r.time_s, r.unmodelled_force_n[0], r.unmodelled_force_n[1], r.state[0], tr.position_m, r.state_sigma[0], r.state[1], tr.velocity_m_s, r.state_sigma[1],
            r.state[2], tr.flywheel_rad_s, r.state_sigma[2], r.excitation_force_n, tr.excitation_n,
            r.wave_elevation_m, tr.elevation_m, r.parameters[1].value, r.parameters[1].interval_95[0], r.parameters[1].interval_95[1]
        );
    }
}
