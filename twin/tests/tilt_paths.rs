//! The tilt's paths in the lumped model against closed forms (MODEL.md §2: z = l·cos β,
//! x = l·sin β, every force projected on the shaft), and each path's share of the
//! energy change from 0 to 15° in the tank's two tilt cases: one path tilted at a time,
//! the others vertical.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common_paths;

use common_paths::scenario;
use twin::hydro::force::{HEAVE, SURGE};
use twin::lumped::{idx, Clutch, Lumped, LumpedEquations, Mode, PathTilts};
use twin::model::NoHooks;
use twin::run::{self, NoObserver};

fn equations(tilt_deg: f64, set: &[&str]) -> LumpedEquations {
    let tilt = format!("frame.tilt_deg={tilt_deg}");
    let mut set = set.to_vec();
    set.push(tilt.as_str());
    let setup = run::setup(&scenario("thesis/ch3-case2.toml", &set)).unwrap();
    Lumped::new(&setup).unwrap().equations
}

const FREE: Mode = Mode {
    clutch: Clutch::Free,
    stuck: false,
    end_stop: 0,
    slide: 0,
    hfw_power: 0,
};

#[test]
fn restoring_force_along_a_tilted_shaft_is_the_buoyancy_at_l_cos_beta_times_cos_beta() {
    // Linear hydrostatics: F = −S·cos²β·l exactly; the sphere cap: ρg(V(d − l cos β) −
    // V₀)·cos β, the cap's volume in closed form.
    let beta = 15f64.to_radians();
    let lin = equations(15.0, &["hydro.hydrostatics=linear", "wave.kind=still"]);
    let s = lin.hydro.heave_stiffness_n_m;
    let cap = equations(15.0, &["wave.kind=still"]);
    let (rho_g, a) = (1000.0 * 9.81, 0.6);
    let d0 = cap.hydro.draft_m;
    let vol = |d: f64| std::f64::consts::PI * d * d * (3.0 * a - d) / 3.0;
    for l in [-0.08, -0.02, 0.03, 0.1] {
        let mut y = lin.initial_state(l, 0.0).y;
        y[idx::VELOCITY] = 0.0;
        let mut dy = vec![0.0; y.len()];
        let f = lin.derivative(0.0, &y, FREE, &mut dy);
        let expect = -s * beta.cos().powi(2) * l;
        assert!(
            (f.hydrostatic_n - expect).abs() < 1e-9 * expect.abs().max(1.0),
            "{l}"
        );
        let y = cap.initial_state(l, 0.0).y;
        let f = cap.derivative(0.0, &y, FREE, &mut dy);
        let expect = rho_g * (vol(d0 - l * beta.cos()) - vol(d0)) * beta.cos();
        assert!(
            (f.hydrostatic_n - expect).abs() < 1e-6 * expect.abs(),
            "{l}: {f:?}"
        );
    }
}

#[test]
fn excitation_along_the_shaft_is_the_projection_of_surge_and_heave_with_their_phases() {
    // Regular wave after the ramp: F(t) = f₁A·sin(ωt + φ₁)·sin β + f₃A·sin(ωt + φ₃)·cos β,
    // whose amplitude is |f₁ sin β·e^{iφ₁} + f₃ cos β·e^{iφ₃}|·A: sampled over a period,
    // its extreme must be that amplitude.
    for tilt in [0.0, 5.0, 15.0] {
        let eq = equations(tilt, &[]);
        let beta = f64::to_radians(tilt);
        let w = 2.618;
        let t0 = 20.0;
        let y = eq.initial_state(0.0, 0.0).y;
        let mut dy = vec![0.0; y.len()];
        let (mut peak, mut dof_peak) = (0.0f64, [0.0f64; 2]);
        let (mut s1, mut c1, mut s3, mut c3) = (0.0, 0.0, 0.0, 0.0);
        let n = 2000;
        for k in 0..n {
            let t = t0 + k as f64 * (2.0 * std::f64::consts::PI / w) / n as f64;
            let f = eq.derivative(t, &y, FREE, &mut dy);
            peak = peak.max(f.excitation_n.abs());
            dof_peak[0] = dof_peak[0].max(f.excitation_dof_n[SURGE].abs());
            dof_peak[1] = dof_peak[1].max(f.excitation_dof_n[HEAVE].abs());
            // Fourier components of each dof at ω.
            s1 += f.excitation_dof_n[SURGE] * (w * t).sin();
            c1 += f.excitation_dof_n[SURGE] * (w * t).cos();
            s3 += f.excitation_dof_n[HEAVE] * (w * t).sin();
            c3 += f.excitation_dof_n[HEAVE] * (w * t).cos();
        }
        let scale = 2.0 / n as f64;
        let (re, im) = (
            (s1 * beta.sin() + s3 * beta.cos()) * scale,
            (c1 * beta.sin() + c3 * beta.cos()) * scale,
        );
        let amplitude = re.hypot(im);
        println!(
            "{tilt}°: surge − heave excitation phase {:.1}°",
            (c1.atan2(s1) - c3.atan2(s3)).to_degrees()
        );
        assert!(
            (peak - amplitude).abs() < 2e-3 * amplitude,
            "{tilt}°: {peak} vs {amplitude}"
        );
        // The surge part is 90° from the heave part for this buoy (a hemisphere in
        // shallow water): the along-shaft amplitude is their quadrature sum to 2 %.
        let quad = (dof_peak[0] * beta.sin()).hypot(dof_peak[1] * beta.cos());
        assert!(
            (amplitude - quad).abs() < 0.02 * quad,
            "{tilt}°: {amplitude} vs {quad}"
        );
    }
}

#[test]
fn added_mass_along_the_shaft_is_a1_sin2_plus_a3_cos2() {
    let eq = equations(15.0, &[]);
    let beta = 15f64.to_radians();
    let a = eq.hydro.added_mass_kg();
    let expect = 78.0 + a[SURGE] * beta.sin().powi(2) + a[HEAVE] * beta.cos().powi(2);
    let y = eq.initial_state(0.0, 0.0).y;
    let st = twin::lumped::State {
        t_s: 0.0,
        y: {
            let mut y = y.clone();
            y[idx::VELOCITY] = 1.0;
            y
        },
        mode: FREE,
    };
    // Kinetic energy of the buoy alone at 1 m/s, with the hydrostatic part at l = 0 zero.
    let e = eq.stored_energy_j(&st);
    assert!(
        (e - 0.5 * expect).abs() < 1e-9 * expect,
        "{e} vs {}",
        0.5 * expect
    );
}

/// Mean generated power of a case at 15° with the paths `paths`, the frame vertical
/// otherwise unless `frame_deg`.
fn power(case: &str, frame_deg: f64, paths: PathTilts) -> f64 {
    let tilt = format!("frame.tilt_deg={frame_deg}");
    let setup = run::setup(&scenario(case, &[tilt.as_str()])).unwrap();
    let mut m = Lumped::with_path_tilts(&setup, paths).unwrap();
    run::drive(&mut m, &setup, &mut NoHooks, &mut NoObserver)
        .unwrap()
        .summary
        .mean_generated_power_w
}

#[test]
fn each_paths_share_of_the_tilts_energy_change() {
    let b = 15f64.to_radians();
    let none = PathTilts::all(0.0);
    let only = |k: usize| {
        let mut p = none;
        match k {
            0 => p.hydrostatic_rad = b,
            1 => p.excitation_rad = b,
            2 => p.radiation_rad = b,
            3 => p.drag_rad = b,
            _ => p.added_mass_rad = b,
        }
        p
    };
    let names = [
        "hydrostatic",
        "excitation",
        "radiation",
        "drag",
        "added mass",
    ];
    for case in ["thesis/ch3-case2.toml", "thesis/ch3-case3.toml"] {
        let p0 = power(case, 0.0, none);
        // The whole tilt, by the paths and by the frame (the same run: the paths are all
        // the frame's tilt acts through with μ_g = 0).
        let all = power(case, 15.0, PathTilts::all(b));
        let by_paths = power(case, 0.0, PathTilts::all(b));
        assert!(
            (all - by_paths).abs() < 1e-9 * all,
            "{case}: {all} vs {by_paths}"
        );
        let mut sum = 0.0;
        let mut shares = Vec::new();
        for (k, name) in names.iter().enumerate() {
            let d = power(case, 0.0, only(k)) / p0 - 1.0;
            sum += d;
            shares.push(d);
            println!("{case}: {name} alone {:+.2} %", 100.0 * d);
        }
        let total = all / p0 - 1.0;
        println!(
            "{case}: all paths {:+.2} %, sum of single paths {:+.2} %",
            100.0 * total,
            100.0 * sum
        );
        // The change is small, so the paths add nearly linearly.
        assert!(
            (sum - total).abs() < 0.25 * total.abs(),
            "{case}: {sum} vs {total}"
        );
        // The restoring force drives it: S·cos²β, 6.7 % softer at 15°, moves the engaged
        // resonance toward both waves.
        let largest = (0..5)
            .max_by(|&i, &j| shares[i].abs().total_cmp(&shares[j].abs()))
            .unwrap();
        assert_eq!(names[largest], "hydrostatic", "{case}: {shares:?}");
    }
}

#[test]
fn radiation_damping_and_drag_along_a_tilted_shaft_are_their_projections() {
    // Constant coefficients (the study's (3.7)–(3.8)): F_r along the shaft =
    // −(B₁ sin²β + B₃ cos²β)·l̇. Morison drag on the absolute velocity at the rest
    // areas ((3.10)–(3.11)): ẋ = l̇ sin β, ż = l̇ cos β, so along the shaft
    // −½ρC_d(A_d1 sin³β + A_d3 cos³β)·l̇|l̇|.
    let beta = 15f64.to_radians();
    let (s, c) = beta.sin_cos();
    let eq = equations(
        15.0,
        &[
            "wave.kind=still",
            "hydro.radiation=constant",
            "hydro.drag_velocity=absolute",
            "hydro.drag_area=rest",
            "buoy.drag_coefficient=1.0",
        ],
    );
    let twin::hydro::force::Radiation::Constant { damping_n_s_m, .. } = eq.hydro.radiation else {
        panic!("constant radiation expected");
    };
    let area = eq.hydro.drag_area_m2;
    for v in [-0.4, -0.05, 0.1, 0.3] {
        let mut y = eq.initial_state(0.0, 0.0).y;
        y[idx::VELOCITY] = v;
        let mut dy = vec![0.0; y.len()];
        let f = eq.derivative(0.0, &y, FREE, &mut dy);
        let rad = -(damping_n_s_m[SURGE] * s * s + damping_n_s_m[HEAVE] * c * c) * v;
        assert!(
            (f.radiation_n - rad).abs() < 1e-9 * rad.abs(),
            "{v}: {} vs {rad}",
            f.radiation_n
        );
        let drag =
            -0.5 * 1000.0 * (area[SURGE] * s.powi(3) + area[HEAVE] * c.powi(3)) * v * v.abs();
        assert!(
            (f.drag_n - drag).abs() < 1e-9 * drag.abs(),
            "{v}: {} vs {drag}",
            f.drag_n
        );
    }
}
