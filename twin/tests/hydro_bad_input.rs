//! Bad hydrodynamic input gives an error that names the file, the line and what was
//! expected; nothing panics.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use twin::hydro::{load, Dimensions, HydroError};

const GOOD_1: &str = "\
  0.000000E+00     1     1   1.0E+00
  0.000000E+00     3     3   2.0E+00
  2.000000E+00     1     1   1.1E+00   0.1E+00
  2.000000E+00     3     3   2.1E+00   0.2E+00
  1.000000E+00     1     1   1.2E+00   0.3E+00
  1.000000E+00     3     3   2.2E+00   0.4E+00
";
const GOOD_3: &str = "\
  2.000000E+00   0.000000E+00     1   1.0E+00   90.0   0.0E+00   1.0E+00
  2.000000E+00   0.000000E+00     3   3.0E+00    0.0   3.0E+00   0.0E+00
  1.000000E+00   0.000000E+00     1   1.0E+00   90.0   0.0E+00   1.0E+00
  1.000000E+00   0.000000E+00     3   3.0E+00    0.0   3.0E+00   0.0E+00
";
const GOOD_HST: &str = "     3     3   3.14E+00\n";

fn write_db(dir: &Path, one: &str, three: &str, hst: &str) -> PathBuf {
    let root = dir.join("body");
    std::fs::write(dir.join("body.1"), one).unwrap();
    std::fs::write(dir.join("body.3"), three).unwrap();
    std::fs::write(dir.join("body.hst"), hst).unwrap();
    root
}

fn err_of(one: &str, three: &str, hst: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let root = write_db(dir.path(), one, three, hst);
    let e = load(&root, Dimensions::default()).unwrap_err();
    e.to_string()
}

#[test]
fn good_numeric_files_load() {
    let dir = tempfile::tempdir().unwrap();
    let root = write_db(dir.path(), GOOD_1, GOOD_3, GOOD_HST);
    let db = load(&root, Dimensions::default()).unwrap();
    assert_eq!(db.omega_rad_s.len(), 2);
    // Period 1 s is ω = 2π; B = B̄ ρ ω.
    let w = 2.0 * std::f64::consts::PI;
    assert!((db.omega_rad_s[1] - w).abs() < 1e-12);
    assert!((db.damping[1][(1, 1)] - 0.4 * 1000.0 * w).abs() < 1e-9);
    assert!((db.added_mass_inf[(1, 1)] - 2000.0).abs() < 1e-9);
    // Any of the files names the same database.
    let via_ext = load(&dir.path().join("body.3"), Dimensions::default()).unwrap();
    assert_eq!(via_ext.omega_rad_s, db.omega_rad_s);
}

#[test]
fn missing_file_names_it() {
    let e = load(Path::new("/nonexistent/hydro/body"), Dimensions::default()).unwrap_err();
    assert!(matches!(e, HydroError::Resolve(_)), "{e}");
    assert!(e.to_string().contains("/nonexistent/hydro/body.1"), "{e}");
    let e = load(Path::new("/nonexistent/x.out"), Dimensions::default()).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/x.out"), "{e}");
}

#[test]
fn truncated_row_names_line_and_column() {
    let bad = GOOD_1.replace("2.1E+00   0.2E+00", "2.1E+00");
    let e = err_of(&bad, GOOD_3, GOOD_HST);
    assert!(e.contains("body.1:4:"), "{e}");
    assert!(e.contains("damping"), "{e}");
}

#[test]
fn nan_is_rejected_with_its_line() {
    let bad = GOOD_3.replace("3.0E+00   0.0E+00\n  1.0", "NaN   0.0E+00\n  1.0");
    let e = err_of(GOOD_1, &bad, GOOD_HST);
    assert!(e.contains("body.3:2:"), "{e}");
    assert!(e.contains("finite number"), "{e}");
}

#[test]
fn non_monotone_frequencies_are_rejected() {
    let bad = format!(
        "{GOOD_1}  1.500000E+00     1     1   1.2E+00   0.3E+00\n  1.500000E+00     3     3   2.2E+00   0.4E+00\n"
    );
    let e = err_of(&bad, GOOD_3, GOOD_HST);
    assert!(e.contains("body.1:7:"), "{e}");
    assert!(e.contains("strictly decreasing"), "{e}");
}

#[test]
fn missing_heave_is_rejected() {
    let bad: String = GOOD_1
        .lines()
        .filter(|l| !l.contains("1.000000E+00     3     3"))
        .map(|l| format!("{l}\n"))
        .collect();
    let e = err_of(&bad, GOOD_3, GOOD_HST);
    assert!(e.contains("(3,3)"), "{e}");
    assert!(e.contains("line 5"), "{e}");
}

#[test]
fn missing_hydrostatics_row_is_rejected() {
    let e = err_of(GOOD_1, GOOD_3, "     1     1   0.0\n");
    assert!(e.contains("body.hst"), "{e}");
    assert!(e.contains("(3,3)"), "{e}");
}

#[test]
fn out_of_unexpected_layout_is_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("weird.out");
    std::fs::write(&p, "WAMIT something\n nothing that looks like a report\n").unwrap();
    let e = load(&p, Dimensions::default()).unwrap_err().to_string();
    assert!(
        e.contains("weird.out") && e.contains("unexpected layout"),
        "{e}"
    );
    std::fs::write(&p, "not even a banner\n").unwrap();
    let e = load(&p, Dimensions::default()).unwrap_err().to_string();
    assert!(e.contains("not a WAMIT .out report"), "{e}");
}

#[test]
fn truncated_out_file_is_an_error_not_a_panic() {
    let full = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/reference/wamit/sphere_deep.out"),
    )
    .unwrap();
    // Cut in the middle of a coefficient table.
    let cut = &full[..full.len() / 2];
    let cut = &cut[..cut.rfind("E+").unwrap() - 3];
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("cut.out");
    std::fs::write(&p, cut).unwrap();
    match load(&p, Dimensions::default()) {
        Err(e) => assert!(e.to_string().contains("cut.out"), "{e}"),
        Ok(db) => panic!(
            "a truncated report loaded {} frequencies",
            db.omega_rad_s.len()
        ),
    }
}
