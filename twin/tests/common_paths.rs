//! Paths to the repository's data, shared by the integration tests of `twin`.
#![allow(dead_code)]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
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
