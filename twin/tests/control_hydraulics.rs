//! Hydraulics of the variable-inertia flywheel (HFW-EHA) and of the control stiffness
//! mechanism (CSM): geometry, force law, valves, lock and energy.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::approx_constant)]

use twin::control::hydraulics::{
    Csm, CsmParams, Eha, EhaParams, HfwChamber, HfwChamberParams, HydraulicsError,
};

fn chamber() -> HfwChamber {
    HfwChamber::new(HfwChamberParams::default()).unwrap()
}

fn eha_at(position_m: f64) -> Eha {
    Eha::new(EhaParams::default(), chamber(), position_m).unwrap()
}

fn run_eha(eha: &mut Eha, dt_s: f64, duration_s: f64, motor_rad_s: f64, flywheel_rad_s: f64) {
    let steps = (duration_s / dt_s).round() as usize;
    for _ in 0..steps {
        eha.step(dt_s, motor_rad_s, flywheel_rad_s).unwrap();
    }
}

// --- HFW chamber ---------------------------------------------------------------------

#[test]
fn hfw_inertia_is_monotone_with_the_documented_span() {
    let c = chamber();
    let stroke = c.params().stroke_m;
    let (low, high) = c.inertia_span_kg_m2();
    assert!((low - 0.0175).abs() < 1e-12, "empty inertia {low}");
    assert!((0.175..0.19).contains(&high), "full inertia {high}");
    let mut previous = c.inertia_kg_m2(0.0);
    for i in 1..=200 {
        let x = stroke * i as f64 / 200.0;
        let inertia = c.inertia_kg_m2(x);
        assert!(inertia > previous, "I not increasing at x = {x}");
        previous = inertia;
        // dI/dx against a central difference.
        let d = 1e-6;
        if x > d && x < stroke - d {
            let fd = (c.inertia_kg_m2(x + d) - c.inertia_kg_m2(x - d)) / (2.0 * d);
            let slope = c.d_inertia_dx_kg_m(x);
            assert!(
                (fd - slope).abs() < 1e-6 * slope,
                "dI/dx {slope} vs {fd} at {x}"
            );
        }
        // The inverse.
        let back = c.position_for_inertia_m(inertia);
        assert!(
            (back - x).abs() < 1e-9,
            "position_for_inertia {back} vs {x}"
        );
    }
    // Outside the stroke the position clamps.
    assert_eq!(c.inertia_kg_m2(-0.1), low);
    assert_eq!(c.inertia_kg_m2(1.0), high);
    assert_eq!(c.position_for_inertia_m(10.0), stroke);
    assert_eq!(c.position_for_inertia_m(0.0), 0.0);
}

#[test]
fn hfw_centrifugal_load_and_reflected_mass() {
    let c = chamber();
    let p = *c.params();
    let x = 0.1;
    let omega = 40.0;
    let r_f = c.free_surface_radius_m(x);
    let a_f = std::f64::consts::PI * p.plunger_bore_m.powi(2) / 4.0;
    let expected = 0.5 * p.oil_density_kg_m3 * omega * omega * r_f * r_f * a_f;
    assert!((c.centrifugal_force_n(omega, x) - expected).abs() < 1e-9 * expected);
    // Supplementary mass at the buoy: I·(k_g/r_p)², 112 kg for the empty wheel.
    let m = c.reflected_mass_kg(0.0, 4.0, 0.05);
    assert!((m - 0.0175 * 6400.0).abs() < 1e-9);
    assert!(c.reflected_mass_kg(p.stroke_m, 4.0, 0.05) > 1120.0);
}

#[test]
fn hfw_rejects_a_channel_too_small_for_the_plunger() {
    let params = HfwChamberParams {
        ring_inner_radius_m: 0.29,
        ..HfwChamberParams::default()
    };
    let err = HfwChamber::new(params).unwrap_err();
    assert!(matches!(
        err,
        HydraulicsError::Parameter {
            name: "plunger_bore_m",
            ..
        }
    ));
    let params = HfwChamberParams {
        ring_inner_radius_m: 0.31,
        ..HfwChamberParams::default()
    };
    assert!(HfwChamber::new(params)
        .unwrap_err()
        .to_string()
        .contains("ring_inner_radius_m"));
}

// --- EHA -------------------------------------------------------------------------------

#[test]
fn eha_constant_motor_speed_moves_the_piston_at_the_pump_flow_over_the_area() {
    for &(dt, flywheel) in &[(0.002, 0.0), (0.005, 0.0), (0.005, 40.0)] {
        let mut eha = eha_at(0.02);
        let p = *eha.params();
        let motor = 200.0;
        run_eha(&mut eha, dt, 0.5, motor, flywheel);
        // D_p·ω_m/A, less the leakage across the piston under the centrifugal load.
        let (pa, pb) = eha.pressures_pa();
        let leak = p.leakage_m3_s_pa * (pa - pb);
        let expected = (p.pump_displacement_m3_rad * motor - leak) / p.piston_area_m2();
        assert!(leak.abs() < 0.03 * p.pump_displacement_m3_rad * motor);
        let v = eha.velocity_m_s();
        assert!(
            (v - expected).abs() < 0.01 * expected,
            "dt {dt}, flywheel {flywheel}: v = {v}, expected {expected}"
        );
        assert!(pa.is_finite() && pb.is_finite());
        // Backwards too, against the centrifugal load.
        run_eha(&mut eha, dt, 0.5, -motor, flywheel);
        let (pa, pb) = eha.pressures_pa();
        let leak = p.leakage_m3_s_pa * (pa - pb);
        let expected = (p.pump_displacement_m3_rad * motor + leak) / p.piston_area_m2();
        let v = eha.velocity_m_s();
        assert!((v + expected).abs() < 0.01 * expected, "back: v = {v}");
    }
}

#[test]
fn eha_lock_holds_the_piston_without_power() {
    let mut eha = eha_at(0.1);
    run_eha(&mut eha, 0.005, 0.3, 150.0, 60.0);
    let before = eha.energy();
    eha.set_lock(true);
    let x = eha.position_m();
    run_eha(&mut eha, 0.005, 5.0, 300.0, 80.0);
    assert!(eha.locked());
    assert_eq!(eha.position_m(), x);
    assert_eq!(eha.velocity_m_s(), 0.0);
    assert_eq!(eha.motor_speed_rad_s(), 0.0);
    let after = eha.energy();
    assert_eq!(after.pump_work_j, before.pump_work_j);
    assert_eq!(after.pump_hydraulic_work_j, before.pump_hydraulic_work_j);
    assert_eq!(after.piston_work_j, before.piston_work_j);
    // Released, the piston moves again.
    eha.set_lock(false);
    run_eha(&mut eha, 0.005, 0.3, 150.0, 0.0);
    assert!(eha.position_m() > x + 0.005);
}

#[test]
fn eha_locked_chambers_equalise_through_the_leakage_as_the_closed_form() {
    // Pumped against the end stop to a pressure difference, then locked: the trapped
    // chambers at fixed volumes relax as ΔP₀·e^(−λt), λ = β_e·C_l·(1/V_a + 1/V_b), with
    // V_a·P_a + V_b·P_b kept and the compression energy lost to the leakage.
    let params = EhaParams {
        leakage_m3_s_pa: 2.0e-11,
        ..EhaParams::default()
    };
    let locked_after_pumping = || {
        let mut eha = Eha::new(params, chamber(), 0.19).unwrap();
        run_eha(&mut eha, 0.005, 0.4, params.motor_speed_max_rad_s, 0.0);
        eha.set_lock(true);
        eha
    };
    let mut one_step = locked_after_pumping();
    let mut many_steps = locked_after_pumping();
    let (pa0, pb0) = one_step.pressures_pa();
    let dp0 = pa0 - pb0;
    assert!(dp0 > 1.0e6, "ΔP₀ = {dp0} Pa");
    let stroke = one_step.chamber().params().stroke_m;
    let area = params.piston_area_m2();
    let x = one_step.position_m();
    let (v_a, v_b) = (
        params.dead_volume_m3 + area * x,
        params.dead_volume_m3 + area * (stroke - x),
    );
    let rate_1_s = params.bulk_modulus_pa * params.leakage_m3_s_pa * (1.0 / v_a + 1.0 / v_b);
    let duration_s = 1.0 / rate_1_s;
    let e0 = one_step.energy();
    let compression0 = one_step.compression_energy_j();
    one_step.step(duration_s, 0.0, 50.0).unwrap();
    run_eha(&mut many_steps, duration_s / 400.0, duration_s, 0.0, 50.0);
    for eha in [&one_step, &many_steps] {
        let (pa, pb) = eha.pressures_pa();
        let expected = dp0 * (-1.0f64).exp();
        assert!(
            ((pa - pb) - expected).abs() < 1e-9 * dp0,
            "ΔP {} vs {expected}",
            pa - pb
        );
        let kept = v_a * pa + v_b * pb;
        assert!((kept - (v_a * pa0 + v_b * pb0)).abs() < 1e-12 * kept);
        let lost = e0.leakage_loss_j;
        let leaked = eha.energy().leakage_loss_j - lost;
        let released = compression0 - eha.compression_energy_j();
        assert!(leaked > 0.0 && (leaked - released).abs() < 1e-9 * released);
        assert_eq!(eha.position_m(), x);
    }
}

#[test]
fn eha_relief_caps_the_pressure_at_the_end_stop() {
    let mut eha = eha_at(0.18);
    let p = *eha.params();
    let stroke = eha.chamber().params().stroke_m;
    let mut peak: f64 = 0.0;
    for _ in 0..1000 {
        eha.step(0.005, p.motor_speed_max_rad_s, 0.0).unwrap();
        let (pa, pb) = eha.pressures_pa();
        peak = peak.max(pa);
        assert!(pa <= p.relief_pressure_pa && pb >= p.reservoir_pressure_pa);
    }
    assert_eq!(eha.position_m(), stroke);
    assert!(peak >= p.relief_pressure_pa * 0.999, "peak {peak}");
    let e = eha.energy();
    assert!(e.relief_loss_j > 0.0);
    // Pumping against the relief: nearly all the pump's hydraulic work is relieved.
    assert!(
        e.relief_loss_j
            > 0.9 * (e.pump_hydraulic_work_j - e.piston_work_j - eha.compression_energy_j())
    );
}

#[test]
fn eha_check_valves_make_up_when_the_centrifugal_load_pulls_the_piston() {
    let mut eha = eha_at(0.05);
    let p = *eha.params();
    run_eha(&mut eha, 0.005, 2.0, 0.0, 80.0);
    let (pa, pb) = eha.pressures_pa();
    assert!(pa >= p.reservoir_pressure_pa && pb > pa);
    assert!(eha.energy().makeup_volume_m3 > 0.0);
    // The trapped chamber b holds the load: A·(P_b − P_a) ≈ F_cf.
    let f_cf = eha.chamber().centrifugal_force_n(80.0, eha.position_m());
    let held = p.piston_area_m2() * (pb - pa);
    assert!(
        (held - f_cf).abs() < 0.05 * f_cf,
        "held {held}, load {f_cf}"
    );
}

#[test]
fn eha_pump_work_covers_the_work_on_the_piston() {
    for &(motor, flywheel) in &[(250.0, 0.0), (-250.0, 70.0), (250.0, 70.0), (-100.0, 90.0)] {
        let start = if motor > 0.0 { 0.02 } else { 0.18 };
        let mut eha = eha_at(start);
        run_eha(&mut eha, 0.004, 2.0, motor, flywheel);
        let e = eha.energy();
        assert!(
            e.pump_work_j >= e.piston_work_j,
            "motor {motor}, flywheel {flywheel}: pump {} < piston {}",
            e.pump_work_j,
            e.piston_work_j
        );
        assert!(e.pump_work_j >= e.pump_hydraulic_work_j);
        // The oil's balance: the pump's work is the piston's, the losses and the oil's
        // compression, within the sub-step's discretisation.
        let balance =
            e.piston_work_j + e.leakage_loss_j + e.relief_loss_j + eha.compression_energy_j();
        let scale = e
            .pump_hydraulic_work_j
            .abs()
            .max(e.piston_work_j.abs())
            .max(1.0);
        assert!(
            (e.pump_hydraulic_work_j - balance).abs() < 0.02 * scale,
            "motor {motor}, flywheel {flywheel}: pump {} vs {balance}",
            e.pump_hydraulic_work_j
        );
        // The piston's balance: pressure and centrifugal work go to damping, stops and
        // its kinetic energy.
        let m = eha.params().piston_mass_kg;
        let kinetic = 0.5 * m * eha.velocity_m_s().powi(2);
        let piston_in = e.piston_work_j + e.centrifugal_work_j;
        let piston_out = e.damping_loss_j + e.end_stop_loss_j + kinetic;
        assert!(
            (piston_in - piston_out).abs() < 0.01 * e.piston_work_j.abs().max(1.0),
            "piston {piston_in} vs {piston_out}"
        );
    }
}

#[test]
fn eha_rejects_bad_input() {
    let mut eha = eha_at(0.1);
    assert!(matches!(
        eha.step(0.0, 1.0, 0.0),
        Err(HydraulicsError::TimeStep { .. })
    ));
    assert!(matches!(
        eha.step(0.005, f64::NAN, 0.0),
        Err(HydraulicsError::Input { .. })
    ));
    let params = EhaParams {
        relief_pressure_pa: 1.0e5,
        ..EhaParams::default()
    };
    let err = Eha::new(params, chamber(), 0.0).unwrap_err();
    assert!(err.to_string().contains("relief_pressure_pa"), "{err}");
}

// --- CSM -------------------------------------------------------------------------------

#[test]
fn csm_static_force_follows_the_geometric_law() {
    let params = CsmParams::default();
    let r = params.lever_radius_m;
    let n = f64::from(params.cylinder_count);
    for &f_cyl in &[0.0, 500.0, 1000.0, 3000.0] {
        for &z in &[-0.3, -0.1, -0.02, 0.0, 0.02, 0.1, 0.3, 1.0] {
            let expected = n * f_cyl * z / (z * z + r * r).sqrt();
            let got = params.static_force_n(f_cyl, z);
            assert!(
                (got - expected).abs() < 1e-9 * (1.0 + expected.abs()),
                "F({z})"
            );
            // A negative spring: along the displacement, odd in z.
            assert!(got * z >= 0.0);
            assert_eq!(got, -params.static_force_n(f_cyl, -z));
        }
        // Small-z slope: dF/dz = n·F_cyl/R = −K_add.
        let d = 1e-5;
        let slope =
            (params.static_force_n(f_cyl, d) - params.static_force_n(f_cyl, -d)) / (2.0 * d);
        let k_add = params.added_stiffness_n_m(f_cyl);
        assert!(
            (slope + k_add).abs() < 1e-6 * (1.0 + k_add.abs()),
            "slope {slope}, K_add {k_add}"
        );
        assert!((k_add + n * f_cyl / r).abs() < 1e-12);
    }
    // Bounded by n·F_cyl for large displacement.
    assert!(params.static_force_n(1000.0, 100.0) < 4000.0);
    // The CSM's own force law with its present cylinder force.
    let csm = Csm::new(params, 1000.0).unwrap();
    let f = csm.cylinder_force_n();
    assert!((f - 1000.0).abs() < 1e-6, "initial cylinder force {f}");
    for &z in &[-0.2, 0.05, 0.15] {
        assert_eq!(csm.force_n(z), params.static_force_n(f, z));
    }
}

#[test]
fn csm_stiffness_for_inverts_the_natural_frequency() {
    let params = CsmParams::default();
    let mass: f64 = 400.0;
    let s_b = 9000.0;
    let natural = (s_b / mass).sqrt();
    for &target in &[2.244, 2.618, 3.142, 4.0] {
        let f = params.stiffness_for(target, mass, s_b);
        assert!(
            f > 0.0 && f < params.force_max_n,
            "target {target}: F = {f}"
        );
        let omega = ((s_b + params.added_stiffness_n_m(f)) / mass).sqrt();
        assert!((omega - target).abs() < 1e-9, "ω_n {omega} vs {target}");
    }
    // At or above the natural frequency the CSM stays off; far below it is bounded.
    assert_eq!(params.stiffness_for(natural, mass, s_b), 0.0);
    assert_eq!(params.stiffness_for(natural * 1.5, mass, s_b), 0.0);
    assert_eq!(params.stiffness_for(0.1, mass, 40000.0), params.force_max_n);
}

fn run_csm(csm: &mut Csm, dt_s: f64, duration_s: f64, set_point_n: f64) {
    let steps = (duration_s / dt_s).round() as usize;
    for _ in 0..steps {
        csm.step(dt_s, set_point_n).unwrap();
    }
}

/// The pressure loop without its dead band and filter: a plain PID on the force.
fn plain_loop() -> CsmParams {
    CsmParams {
        force_dead_band_n: 0.0,
        force_filter_time_s: 0.0,
        kp_per_n: 0.04,
        ki_per_n_s: 0.2,
        ..CsmParams::default()
    }
}

#[test]
fn csm_pressure_loop_realises_the_force_set_point() {
    // (parameters, relative tolerance, absolute tolerance N): with the dead band the
    // loop stops once within a quarter of it and acts again when the leakage has taken
    // the force out of it.
    let dead_band = CsmParams::default().force_dead_band_n;
    for (params, relative, absolute) in [
        (plain_loop(), 0.01, 0.0),
        (CsmParams::default(), 0.0, dead_band),
    ] {
        let mut csm = Csm::new(params, 0.0).unwrap();
        for &set_point in &[1000.0, 2500.0, 500.0] {
            run_csm(&mut csm, 0.005, 30.0, set_point);
            let f = csm.cylinder_force_n();
            assert!(
                (f - set_point).abs() <= relative * set_point + absolute,
                "set point {set_point}: F_cyl {f} ({params:?})"
            );
            assert!(csm.node_pressure_pa() < params.relief_pressure_pa);
        }
        let e = csm.energy();
        assert!(e.pump_work_j > 0.0 && e.valve_loss_j > 0.0);
        // Holding still costs only the leakage's make-up.
        let before = csm.energy().pump_work_j;
        run_csm(&mut csm, 0.005, 10.0, 500.0);
        let held_w = (csm.energy().pump_work_j - before) / 10.0;
        assert!(held_w < 5.0, "holding power {held_w} W");
    }
}

/// Runs a CSM at `set_point_n` with the buoy heaving sinusoidally for 30 s; returns the
/// CSM and the mean and extremes of the cylinder force after 10 s.
fn heave_csm(params: CsmParams, set_point_n: f64) -> (Csm, f64, f64, f64) {
    let mut csm = Csm::new(params, set_point_n).unwrap();
    let dt = 0.004;
    let omega = 2.618;
    let amplitude = 0.08;
    let (mut sum, mut n, mut lo, mut hi) = (0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY);
    let steps = (30.0 / dt) as usize;
    for i in 0..steps {
        let t = i as f64 * dt;
        csm.set_motion(
            amplitude * (omega * t).sin(),
            amplitude * omega * (omega * t).cos(),
        )
        .unwrap();
        csm.step(dt, set_point_n).unwrap();
        if t > 10.0 {
            let f = csm.cylinder_force_n();
            sum += f;
            n += 1.0;
            lo = lo.min(f);
            hi = hi.max(f);
        }
    }
    (csm, sum / n, lo, hi)
}

#[test]
fn csm_holds_the_force_while_the_buoy_heaves_and_books_its_power() {
    let set_point = 1000.0;
    // A plain PID holds the force tightly by pumping against the breathing.
    let (plain, mean, lo, hi) = heave_csm(plain_loop(), set_point);
    assert!(
        (lo - set_point).abs().max((hi - set_point).abs()) < 0.05 * set_point,
        "force ripple {lo}..{hi} N"
    );
    assert!((mean - set_point).abs() < 0.01 * set_point, "mean {mean} N");
    // The default loop holds the mean and lets the accumulator take the breathing.
    let params = CsmParams::default();
    let (held, mean, lo, hi) = heave_csm(params, set_point);
    assert!(
        (mean - set_point).abs() <= params.force_dead_band_n,
        "mean {mean} N"
    );
    assert!(hi - lo < 0.25 * set_point, "force swing {lo}..{hi} N");
    for csm in [&plain, &held] {
        let e = csm.energy();
        // What the pump gives is spent in the valve and the seals or done on the buoy.
        assert!(e.pump_work_j >= e.valve_loss_j + e.leakage_loss_j - e.buoy_work_j.abs());
    }
    let (plain_w, held_w) = (plain.energy().pump_work_j, held.energy().pump_work_j);
    assert!(plain_w > 0.0);
    assert!(
        held_w < 0.1 * plain_w,
        "pump work: dead band and filter {held_w} J, plain PID {plain_w} J"
    );
}

#[test]
fn csm_relief_caps_the_node() {
    let params = CsmParams {
        force_max_n: 20000.0,
        ..CsmParams::default()
    };
    let mut csm = Csm::new(params, 0.0).unwrap();
    run_csm(&mut csm, 0.005, 60.0, 20000.0);
    assert!(csm.node_pressure_pa() <= params.relief_pressure_pa * (1.0 + 1e-9));
    assert!(csm.energy().relief_loss_j > 0.0);
}

#[test]
fn eha_free_piston_converges_with_its_sub_step() {
    // At a 5 ms step the free piston takes sub-steps of ω_h,max·h ≤ 0.4; steps 256 times
    // shorter take one sub-step each, at ω_h,max·h ≈ 0.05. Pumping against the
    // centrifugal load, with the motor reversing, the pump's work, the centrifugal work
    // and the piston's travel agree within 2e-4 (measured 4e-8, 6.6e-5 and 6.3e-5: a
    // first-order method, whose error halves with the sub-step).
    let run = |dt_s: f64| {
        let mut eha = eha_at(0.05);
        for (motor_rad_s, duration_s) in [(150.0, 0.6), (-80.0, 0.4), (220.0, 0.5)] {
            run_eha(&mut eha, dt_s, duration_s, motor_rad_s, 60.0);
        }
        eha
    };
    let coarse = run(0.005);
    let fine = run(0.005 / 256.0);
    let (ec, ef) = (coarse.energy(), fine.energy());
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(ef.pump_work_j.abs() > 1.0, "pump work {} J", ef.pump_work_j);
    assert!(
        rel(ec.pump_work_j, ef.pump_work_j) < 2e-4,
        "pump work {} J against {} J",
        ec.pump_work_j,
        ef.pump_work_j
    );
    assert!(
        rel(ec.centrifugal_work_j, ef.centrifugal_work_j) < 2e-4,
        "centrifugal work {} J against {} J",
        ec.centrifugal_work_j,
        ef.centrifugal_work_j
    );
    let travel = fine.position_m() - 0.05;
    assert!(travel > 0.01 && (coarse.position_m() - fine.position_m()).abs() < 2e-4 * travel);
}
