//! Radiation memory against closed forms: K(t) of a Gaussian damping curve, the
//! state-space realisation of an exactly rational kernel, and the state-space force
//! against the direct convolution and the frequency-domain coefficients.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::approx_constant)]

mod common_paths;

use nalgebra::{Complex, DVector};
use twin::hydro::memory::{self, Convolution};
use twin::hydro::{load, Dimensions, Dof};

/// B(ω) = e^{−αω²} ⇒ K(t) = e^{−t²/(4α)} / √(πα).
#[test]
fn kernel_of_gaussian_damping_matches_closed_form() {
    let alpha = 0.25;
    let omega: Vec<f64> = (0..=300).map(|k| k as f64 * 0.05).collect();
    let b: Vec<f64> = omega.iter().map(|w| (-alpha * w * w).exp()).collect();
    let times: Vec<f64> = (0..40).map(|k| k as f64 * 0.1).collect();
    let k = memory::impulse_response(&omega, &b, &times);
    for (t, kv) in times.iter().zip(&k) {
        let exact = (-t * t / (4.0 * alpha)).exp() / (std::f64::consts::PI * alpha).sqrt();
        assert!((kv - exact).abs() < 2e-4, "t={t}: {kv} vs {exact}");
    }
}

/// K(t) = c e^{−at} cos(bt) has K̂(ω) = c (a + iω) / ((a + iω)² + b²): a second-order
/// system. The fit must find order 2 (or close) with a tiny misfit and the right poles.
#[test]
fn state_space_recovers_a_rational_kernel() {
    let (a, b, c) = (0.8, 2.5, 300.0);
    let khat = |w: f64| {
        let s = Complex::new(a, w);
        Complex::new(c, 0.0) * s / (s * s + Complex::new(b * b, 0.0))
    };
    // This kernel has B(0) ≠ 0 (unlike a radiation kernel), so the table starts at ω = 0.
    let omega: Vec<f64> = (0..=300).map(|k| k as f64 * 0.05).collect();
    let damping: Vec<f64> = omega.iter().map(|&w| khat(w).re).collect();
    let a_inf = 50.0;
    let added: Vec<f64> = omega.iter().map(|&w| a_inf + khat(w).im / w).collect();
    let fit = memory::fit(&omega, &damping, &added, a_inf, 0.01);
    assert!(fit.meets_tolerance, "error {:?}", fit.error);
    assert!(
        fit.state_space.order() <= 4,
        "order {}",
        fit.state_space.order()
    );
    let poles = fit.state_space.poles();
    let target = Complex::new(-a, b);
    assert!(
        poles.iter().any(|p| (p - target).norm() < 0.05),
        "poles {poles:?}"
    );
}

/// Sinusoidal motion x = X sin ωt: in steady state the memory force μ must equal
/// Re(K̂(ω)·V e^{iωt}) with K̂ = B + iω(A − A∞) taken from the BEM table, both by the
/// state-space model and by the direct convolution.
#[test]
fn memory_force_matches_frequency_domain_in_steady_state() {
    let db = load(
        &common_paths::reference("wamit/sphere_deep.out"),
        Dimensions::default(),
    )
    .unwrap();
    // This table's own A(ω) − A(∞) and B(ω) agree to 2.3 % through the kernel
    // (Kramers–Kronig, truncated at 12 rad/s), which bounds any fit of A.
    let fit = memory::fit_mode(&db, Dof::Heave, 0.03);
    assert!(fit.meets_tolerance, "{:?}", fit.error);
    // The fit comes in real modal form (its derivative O(n)), so what follows tests it.
    assert!(
        fit.state_space.modal_blocks().is_some(),
        "{}",
        fit.state_space.a
    );
    let consistency = memory::kernel_consistency(&db, Dof::Heave, &fit.kernel);
    assert!(
        fit.error.added_mass < consistency + 0.005,
        "{:?} vs {consistency}",
        fit.error
    );
    let omega = 1.0;
    let c = db.mode_at(Dof::Heave, omega).unwrap();
    let khat = Complex::new(
        c.damping,
        omega * (c.added_mass - db.added_mass_inf[(1, 1)]),
    );
    let dt = fit.kernel.dt_s;
    let mut conv = Convolution::new(fit.kernel.clone());
    let ss = &fit.state_space;
    let mut z = DVector::zeros(ss.order());
    let n = (60.0 / dt) as usize;
    let (mut err_ss, mut err_conv, mut peak) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..=n {
        let t = k as f64 * dt;
        let v = omega * (omega * t).cos(); // x = sin ωt, X = 1 m
        let mu_conv = conv.push(v);
        let mu_ss = ss.output(&z, v);
        // Exact steady state: V = ω (phasor of cos), μ = Re(K̂ ω e^{iωt}).
        let exact = (khat * Complex::new(omega, 0.0) * Complex::from_polar(1.0, omega * t)).re;
        if t > 40.0 {
            err_ss = err_ss.max((mu_ss - exact).abs());
            err_conv = err_conv.max((mu_conv - exact).abs());
            peak = peak.max(exact.abs());
        }
        // RK4 on the state.
        let f = |zz: &DVector<f64>, tt: f64| ss.derivative(zz, omega * (omega * tt).cos());
        let k1 = f(&z, t);
        let k2 = f(&(&z + &k1 * (dt / 2.0)), t + dt / 2.0);
        let k3 = f(&(&z + &k2 * (dt / 2.0)), t + dt / 2.0);
        let k4 = f(&(&z + &k3 * dt), t + dt);
        z += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
    }
    assert!(err_ss / peak < 0.03, "state space {}", err_ss / peak);
    assert!(err_conv / peak < 0.03, "convolution {}", err_conv / peak);
}

#[test]
fn ogilvie_estimate_of_added_mass_inf_is_close_to_wamit() {
    let db = load(
        &common_paths::reference("wamit/sphere_deep.out"),
        Dimensions::default(),
    )
    .unwrap();
    let est = memory::estimate_added_mass_inf(&db, Dof::Heave);
    let rel = (est - db.added_mass_inf[(1, 1)]).abs() / db.added_mass_inf[(1, 1)];
    assert!(rel < 0.02, "A∞ estimate off by {rel}");
}
