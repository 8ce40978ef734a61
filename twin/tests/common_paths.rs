//! Paths to the repository's data, shared by the integration tests of `twin`.
#![allow(dead_code)]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A shipped scenario under `assets/scenarios/` with `--set` overrides.
pub fn scenario(name: &str, set: &[&str]) -> twin::scenario::Scenario {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    twin::scenario::Scenario::load(&repo().join("assets/scenarios").join(name), &set).unwrap()
}

pub fn reference(name: &str) -> PathBuf {
    repo().join("assets/reference").join(name)
}

/// Rows of the Hulme (1982) table: (mode, ka, mu, lambda); the `inf` rows are skipped.
pub fn hulme_rows() -> Vec<(String, f64, f64, f64)> {
    let text = std::fs::read_to_string(reference("hulme1982_hemisphere.csv")).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("mode"))
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let ka: f64 = f[1].parse().ok()?;
            if !ka.is_finite() {
                return None;
            }
            Some((f[0].to_string(), ka, f[2].parse().ok()?, f[3].parse().ok()?))
        })
        .collect()
}

/// μ = A/(ρ·⅔πa³) and λ = B/(ρ·⅔πa³·ω) of one mode at ka, interpolated.
pub fn mu_lambda_at(
    db: &twin::hydro::HydroDatabase,
    dof: twin::hydro::Dof,
    radius_m: f64,
    ka: f64,
) -> (f64, f64) {
    let omega = (ka * db.gravity_m_s2 / radius_m).sqrt();
    let c = db.mode_at(dof, omega).unwrap();
    let scale = db.density_kg_m3 * 2.0 / 3.0 * std::f64::consts::PI * radius_m.powi(3);
    (c.added_mass / scale, c.damping / (scale * omega))
}

/// Compares a deep-water hemisphere database with Hulme's table: 3 % of the value, or
/// 0.01 absolute where the value is near zero (λ → 0 at both ends of the range); the
/// doubtful surge row ka = 0.7 (see the CSV header) 5 %. Returns the worst row.
pub fn check_against_hulme(db: &twin::hydro::HydroDatabase, radius_m: f64) -> (f64, String) {
    use twin::hydro::Dof;
    let mut worst = (0.0, String::new());
    for (mode, ka, mu, lambda) in hulme_rows() {
        if ka == 0.0 {
            continue;
        }
        let dof = if mode == "heave" {
            Dof::Heave
        } else {
            Dof::Surge
        };
        let (m, l) = mu_lambda_at(db, dof, radius_m, ka);
        let tol = if mode == "surge" && ka == 0.7 {
            0.05
        } else {
            0.03
        };
        for (name, got, want) in [("mu", m, mu), ("lambda", l, lambda)] {
            let err = (got - want).abs();
            let ok = err <= tol * want.abs() || err <= 0.01;
            assert!(ok, "{mode} ka={ka} {name}: {got:.4} vs Hulme {want:.4}");
            let rel = err / want.abs().max(0.01);
            if rel > worst.0 {
                worst = (rel, format!("{mode} ka={ka} {name}: {got:.4} vs {want:.4}"));
            }
        }
    }
    worst
}
