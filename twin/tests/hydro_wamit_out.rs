//! The WAMIT readers against real WAMIT reports: values read off the files by hand, the
//! non-dimensionalisation undone, and the deep-water sphere against Hulme (1982).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common_paths;

use common_paths::reference;
use twin::hydro::{load, Dimensions};

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

#[test]
fn sphere_deep_values_read_by_hand() {
    let db = load(&reference("wamit/sphere_deep.out"), Dimensions::default()).unwrap();
    assert_eq!(db.omega_rad_s.len(), 240);
    assert_eq!(db.depth_m, Some(f64::INFINITY));
    assert!(close(db.gravity_m_s2, 9.81, 1e-12));
    // "Wave period = zero": A33 = 1.308768E+02 → A(∞) = 130.8768·ρ·L³.
    assert!(close(db.added_mass_inf[(1, 1)], 130.8768e3, 1e-6));
    assert!(close(db.added_mass_inf[(0, 0)], 71.57346e3, 1e-6));
    assert!(!db.added_mass_inf_estimated);
    // Period 125.6637 s (the lowest frequency): A33 = 2.187970E+02, B33 = 7.833665E-01.
    let w0 = 2.0 * std::f64::consts::PI / 125.6637;
    assert!(close(db.omega_rad_s[0], w0, 1e-6));
    assert!(close(db.added_mass[0][(1, 1)], 218.7970e3, 1e-6));
    assert!(close(db.damping[0][(1, 1)], 0.7833665e3 * w0, 1e-6));
    // Diffraction (not Haskind) heave force 7.840850E+01 at 0°: X = X̄·ρ·g·L².
    assert!(close(
        db.excitation[0][1].re,
        78.40850 * 1000.0 * 9.81,
        1e-6
    ));
    assert!(db.excitation[0][1].im.abs() < 1e-6 * db.excitation[0][1].re);
    // Surge 1.000113E-01 at +90°.
    assert!(close(
        db.excitation[0][0].im,
        0.1000113 * 1000.0 * 9.81,
        1e-6
    ));
    // Hydrostatics: C(3,3) = 78.531 → ρ g L² C̄; volume 261.724 m³.
    assert!(close(
        db.hydrostatic_stiffness[(1, 1)],
        78.531 * 1000.0 * 9.81,
        1e-9
    ));
    assert!(close(db.displaced_volume_m3.unwrap(), 261.724, 1e-9));
    // ω sorted increasing although the file lists periods from long to short.
    assert!(db.omega_rad_s.windows(2).all(|w| w[1] > w[0]));
}

#[test]
fn hemisphere_h50_values_read_by_hand() {
    let dims = Dimensions {
        density_kg_m3: 1025.0,
        gravity_m_s2: None,
    };
    let db = load(&reference("wamit/hemisphere_h50.out"), dims).unwrap();
    assert_eq!(db.omega_rad_s.len(), 120);
    assert_eq!(db.depth_m, Some(50.0));
    assert!(close(db.gravity_m_s2, 9.80665, 1e-12));
    // Period 0.5 s is the highest frequency (the file lists periods from short to long).
    let k = db.omega_rad_s.len() - 1;
    let w = 4.0 * std::f64::consts::PI;
    assert!(close(db.omega_rad_s[k], w, 1e-9));
    assert!(close(db.added_mass[k][(0, 0)], 69.85170 * 1025.0, 1e-6));
    assert!(close(
        db.damping[k][(0, 0)],
        6.154870e-02 * 1025.0 * w,
        1e-6
    ));
    // Surge–pitch coupling (1,5): k = 4 → ρ L⁴ with L = 1.
    assert!(close(db.added_mass[k][(0, 2)], 139.6739 * 1025.0, 1e-6));
    // Diffraction surge 1.030091E-01 at −88°.
    let x = db.excitation[k][0];
    assert!(close(x.norm(), 0.1030091 * 1025.0 * 9.80665, 1e-6));
    assert!((x.arg().to_degrees() + 88.0).abs() < 1e-9);
    // Zero and infinite frequency blocks.
    assert!(close(db.added_mass_inf[(1, 1)], 130.9120 * 1025.0, 1e-6));
    assert!(close(
        db.hydrostatic_stiffness[(1, 1)],
        78.514 * 1025.0 * 9.80665,
        1e-9
    ));
}

/// The reader's non-dimensionalisation checked against the published solution: WAMIT's
/// sphere (radius 5 m, half submerged, deep water) must match Hulme's hemisphere.
#[test]
fn sphere_deep_matches_hulme() {
    let db = load(&reference("wamit/sphere_deep.out"), Dimensions::default()).unwrap();
    let a = 5.0;
    let worst = common_paths::check_against_hulme(&db, a);
    eprintln!("worst row: {} ({:.2} %)", worst.1, worst.0 * 100.0);
    // Zero- and infinite-frequency limits: μ(0) = 0.8310, μ(∞) = 0.5 in heave.
    let scale = 1000.0 * 2.0 / 3.0 * std::f64::consts::PI * a.powi(3);
    assert!(close(db.added_mass_inf[(1, 1)] / scale, 0.5, 0.005));
    assert!(close(db.added_mass_inf[(0, 0)] / scale, 0.2732, 0.01));
}
