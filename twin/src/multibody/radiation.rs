//! The radiation memory of the multibody model: each mode's state space discretised
//! exactly for the step.

use nalgebra::{DMatrix, DVector};

use crate::hydro::force::{BuoyHydro, Radiation};

/// The radiation memory of one mode discretised exactly for the step (zero-order hold on
/// the velocity): z ← Φ z + Γ v.
#[derive(Debug, Clone)]
pub(super) struct DiscreteMemory {
    phi: DMatrix<f64>,
    gamma: DVector<f64>,
    c: DVector<f64>,
    d: f64,
    z: DVector<f64>,
}

impl DiscreteMemory {
    pub(super) fn new(ss: &crate::hydro::memory::StateSpace, dt: f64) -> Self {
        let n = ss.order();
        // Augmented exponential [[A, B], [0, 0]]·dt gives Φ and Γ together.
        let mut m = DMatrix::<f64>::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&(&ss.a * dt));
        m.view_mut((0, n), (n, 1)).copy_from(&(&ss.b * dt));
        let e = m.exp();
        Self {
            phi: e.view((0, 0), (n, n)).into_owned(),
            gamma: e.view((0, n), (n, 1)).column(0).into_owned(),
            c: ss.c.clone(),
            d: ss.d,
            z: DVector::zeros(n),
        }
    }

    pub(super) fn output(&self, velocity: f64) -> f64 {
        self.c.dot(&self.z) + self.d * velocity
    }

    pub(super) fn advance(&mut self, velocity: f64) {
        self.z = &self.phi * &self.z + &self.gamma * velocity;
    }
}

/// The memory states rebuilt from the force element's state-space models.
pub(super) fn memories(hydro: &BuoyHydro, dt: f64) -> Option<[DiscreteMemory; 2]> {
    match &hydro.radiation {
        Radiation::Memory { .. } => {
            let (s, h) = hydro.state_spaces()?;
            Some([DiscreteMemory::new(&s, dt), DiscreteMemory::new(&h, dt)])
        }
        _ => None,
    }
}
