//! A fitted radiation mode as the force element keeps it, and stores that keep fits
//! between runs.
//!
//! The state-space fit of [`memory::fit`] is the dearest part of preparing a run (a few
//! tenths of a second against about a hundredth for simulating a minute with the lumped
//! model). A fit depends only on one mode's table (frequencies, B(ω), A(ω), A(∞)), the
//! tolerance and the fitting code, so [`FitKey`] holds exactly those as bytes and a
//! [`FitStore`] may hand back a fit made earlier for the same key. A store never changes
//! a result: what it gives back must be the same numbers, bit for bit, as a fresh fit
//! (the command line's disk cache keeps every f64 as its bits).

use super::dof::Dof;
use super::memory::{self, FitError, RadiationFit, RadiationTable, StateSpace};

/// Version of the fitting code in every [`FitKey`]: raise it when [`memory::fit`] changes
/// what it returns, so that stored fits of the old code are no longer found.
pub const FIT_VERSION: u32 = 2;

/// What the force element keeps of a fit of one mode.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedMode {
    /// The state space (with its direct term).
    pub state_space: StateSpace,
    /// Its misfit against the table.
    pub error: FitError,
    /// A(∞) the time-domain model uses with this state space.
    pub added_mass_inf_time_domain: f64,
    /// A(∞) of the database.
    pub added_mass_inf_bem: f64,
}

impl From<&RadiationFit> for FittedMode {
    fn from(f: &RadiationFit) -> Self {
        Self {
            state_space: f.state_space.clone(),
            error: f.error,
            added_mass_inf_time_domain: f.added_mass_inf_time_domain,
            added_mass_inf_bem: f.added_mass_inf_bem,
        }
    }
}

/// Everything a fit depends on, as bytes: the fitting code's version, the mode, the
/// tolerance and the mode's table, every f64 as its little-endian bits.
#[derive(Debug, Clone, PartialEq)]
pub struct FitKey {
    /// The mode.
    pub dof: Dof,
    /// The tolerance asked for.
    pub tolerance: f64,
    /// The canonical bytes of version, mode, tolerance and table.
    pub bytes: Vec<u8>,
}

impl FitKey {
    /// The key of fitting `dof` of `table` to `tolerance`.
    pub fn new<T: RadiationTable + ?Sized>(table: &T, dof: Dof, tolerance: f64) -> Self {
        let t = table.mode_table(dof);
        let mut bytes = Vec::with_capacity(32 + 24 * t.omega_rad_s.len());
        bytes.extend_from_slice(b"wec-twin-fit");
        bytes.extend_from_slice(&FIT_VERSION.to_le_bytes());
        bytes.push(dof as u8);
        let mut put = |x: f64| bytes.extend_from_slice(&x.to_bits().to_le_bytes());
        put(tolerance);
        put(t.added_mass_inf);
        put(t.omega_rad_s.len() as f64);
        for ((w, b), a) in t.omega_rad_s.iter().zip(&t.damping).zip(&t.added_mass) {
            put(*w);
            put(*b);
            put(*a);
        }
        Self {
            dof,
            tolerance,
            bytes,
        }
    }
}

/// Where fits made earlier may be found. Implementations must be safe to share between
/// threads (a sweep prepares databases in parallel).
pub trait FitStore: Sync {
    /// A fit stored under `key`, if there is one that can be trusted.
    fn load(&self, key: &FitKey) -> Option<FittedMode>;
    /// Keeps a fit made for `key` (failures to keep it are the store's business).
    fn store(&self, key: &FitKey, fit: &FittedMode);
}

/// A store that keeps nothing: every fit is made afresh.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoFitStore;

impl FitStore for NoFitStore {
    fn load(&self, _key: &FitKey) -> Option<FittedMode> {
        None
    }
    fn store(&self, _key: &FitKey, _fit: &FittedMode) {}
}

/// Whether a fit came from the store or was made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FitOrigin {
    /// Found in the store.
    Stored,
    /// Fitted now (and offered to the store).
    Fitted,
}

/// The fit of `dof` of `table` to `tolerance`: from `store` when it has one, else made
/// with [`memory::fit_mode`] and offered to `store`.
pub fn fit_mode_stored<T: RadiationTable + ?Sized>(
    table: &T,
    dof: Dof,
    tolerance: f64,
    store: &dyn FitStore,
) -> (FittedMode, FitOrigin) {
    let key = FitKey::new(table, dof, tolerance);
    if let Some(fit) = store.load(&key) {
        return (fit, FitOrigin::Stored);
    }
    let fit = FittedMode::from(&memory::fit_mode(table, dof, tolerance));
    store.store(&key, &fit);
    (fit, FitOrigin::Fitted)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use std::sync::Mutex;

    use super::*;
    use crate::hydro::memory::ModeTable;

    /// One oscillator's radiation: B(ω) a resonance peak, A(ω) its Kramers–Kronig partner.
    struct Table {
        omega: Vec<f64>,
        scale: f64,
    }

    impl RadiationTable for Table {
        fn mode_table(&self, _dof: Dof) -> ModeTable<'_> {
            let (w0, zeta) = (2.0f64, 0.3f64);
            let k = |w: f64| {
                let s = nalgebra::Complex::new(0.0, w);
                self.scale * 2.0 * zeta * w0 * s / (s * s + 2.0 * zeta * w0 * s + w0 * w0)
            };
            ModeTable {
                omega_rad_s: &self.omega,
                damping: self.omega.iter().map(|&w| k(w).re).collect(),
                added_mass: self.omega.iter().map(|&w| 10.0 + k(w).im / w).collect(),
                added_mass_inf: 10.0,
            }
        }
    }

    fn table(scale: f64) -> Table {
        Table {
            omega: (1..=60).map(|k| 0.1 * k as f64).collect(),
            scale,
        }
    }

    #[derive(Default)]
    struct Counting {
        kept: Mutex<Vec<(FitKey, FittedMode)>>,
    }

    impl FitStore for Counting {
        fn load(&self, key: &FitKey) -> Option<FittedMode> {
            let kept = self.kept.lock().unwrap();
            kept.iter().find(|(k, _)| k == key).map(|(_, f)| f.clone())
        }
        fn store(&self, key: &FitKey, fit: &FittedMode) {
            self.kept.lock().unwrap().push((key.clone(), fit.clone()));
        }
    }

    #[test]
    fn a_stored_fit_is_found_only_under_the_same_inputs() {
        let store = Counting::default();
        let t = table(5.0);
        let (first, o1) = fit_mode_stored(&t, Dof::Heave, 0.02, &store);
        assert_eq!(o1, FitOrigin::Fitted);
        let (again, o2) = fit_mode_stored(&t, Dof::Heave, 0.02, &store);
        assert_eq!(o2, FitOrigin::Stored);
        assert_eq!(first, again);
        // Another tolerance, another mode or another table is another key.
        assert_eq!(
            fit_mode_stored(&t, Dof::Heave, 0.01, &store).1,
            FitOrigin::Fitted
        );
        assert_eq!(
            fit_mode_stored(&t, Dof::Surge, 0.02, &store).1,
            FitOrigin::Fitted
        );
        assert_eq!(
            fit_mode_stored(&table(5.000001), Dof::Heave, 0.02, &store).1,
            FitOrigin::Fitted
        );
        assert_eq!(store.kept.lock().unwrap().len(), 4);
    }

    #[test]
    fn the_key_changes_with_every_input() {
        let t = table(5.0);
        let base = FitKey::new(&t, Dof::Heave, 0.02);
        assert_eq!(base, FitKey::new(&table(5.0), Dof::Heave, 0.02));
        assert_ne!(base, FitKey::new(&t, Dof::Heave, 0.03));
        let mut shifted = table(5.0);
        shifted.omega[7] += 1e-12;
        assert_ne!(base.bytes, FitKey::new(&shifted, Dof::Heave, 0.02).bytes);
    }

    #[test]
    fn a_fresh_fit_equals_the_stored_one_bit_for_bit() {
        let t = table(3.0);
        let fresh = FittedMode::from(&memory::fit_mode(&t, Dof::Heave, 0.02));
        let (stored, _) = fit_mode_stored(&t, Dof::Heave, 0.02, &NoFitStore);
        assert_eq!(fresh, stored);
        assert!(fresh.state_space.order() >= 1);
    }
}
