//! The couplings Rapier has no joint for: rack–pinion and gear meshes with backlash,
//! and the one-way clutches, as implicit spring–dampers on joint coordinates.

use super::{CouplingParams, DD, DU, L, NQ, PD, PU, TH};

/// One implicit coupling: a unilateral (or two-sided with a gap) spring–damper on a
/// generalized deflection δ = J·q between joint coordinates.
#[derive(Debug, Clone, Copy)]
pub(super) struct Coupling {
    /// Indices into the joint-coordinate vector and their coefficients.
    pub(super) terms: [(usize, f64); 2],
    pub(super) stiffness: f64,
    pub(super) damping: f64,
    /// Half width of the dead zone.
    pub(super) half_gap: f64,
    /// Only compression above the gap transmits (one-way clutch).
    pub(super) one_way: bool,
    /// Rest offset (the sprag's ratchet angle).
    pub(super) rest: f64,
}

/// Solves the couplings implicitly for a step of `h` from coordinates `q` and the
/// velocities `u_star` the explicit forces give; returns each coupling's impulse λ.
pub(super) fn solve(
    couplings: &mut [Coupling; 6],
    inertia: &[f64; NQ],
    q: &[f64; NQ],
    u_star: &[f64; NQ],
    h: f64,
) -> [f64; 6] {
    // Sprag ratchets: the rest angle follows a slipping clutch.
    for c in couplings.iter_mut().filter(|c| c.one_way) {
        let psi = c.terms[0].1 * q[c.terms[0].0] + c.terms[1].1 * q[c.terms[1].0];
        if psi < c.rest {
            c.rest = psi;
        }
    }
    let mut lambda = [0.0; 6];
    let mut du = [0.0; NQ];
    for _ in 0..12 {
        let mut change = 0.0f64;
        for (i, c) in couplings.iter().enumerate() {
            let delta = c.terms[0].1 * q[c.terms[0].0] + c.terms[1].1 * q[c.terms[1].0] - c.rest;
            let ju = c.terms[0].1 * (u_star[c.terms[0].0] + du[c.terms[0].0])
                + c.terms[1].1 * (u_star[c.terms[1].0] + du[c.terms[1].0]);
            let w = c.terms[0].1.powi(2) / inertia[c.terms[0].0]
                + c.terms[1].1.powi(2) / inertia[c.terms[1].0];
            // Velocity without this coupling's own current impulse.
            let ju0 = ju - w * lambda[i];
            let k = c.stiffness;
            let cd = c.damping;
            // Try each side of the dead zone.
            let solve = |offset: f64| -> f64 {
                -h * (k * (delta - offset) + (0.5 * k * h + cd) * ju0)
                    / (1.0 + h * (0.5 * k * h + cd) * w)
            };
            let mut new = 0.0;
            // Compression beyond +gap (pushes δ back: λ < 0).
            let lp = solve(c.half_gap);
            let end_p = delta + h * (ju0 + w * lp);
            if 0.5 * (delta + end_p) > c.half_gap && lp < 0.0 {
                new = lp;
            } else if !c.one_way {
                let ln = solve(-c.half_gap);
                let end_n = delta + h * (ju0 + w * ln);
                if 0.5 * (delta + end_n) < -c.half_gap && ln > 0.0 {
                    new = ln;
                }
            }
            let d = new - lambda[i];
            if d != 0.0 {
                du[c.terms[0].0] += c.terms[0].1 * d / inertia[c.terms[0].0];
                du[c.terms[1].0] += c.terms[1].1 * d / inertia[c.terms[1].0];
                lambda[i] = new;
                change = change.max(d.abs());
            }
        }
        if change < 1e-12 {
            break;
        }
    }
    lambda
}

/// The generalized impulse on each coordinate, Σ_c λ_c J_cj.
pub(super) fn generalized(couplings: &[Coupling; 6], lambda: &[f64; 6]) -> [f64; NQ] {
    let mut gen = [0.0; NQ];
    for (i, c) in couplings.iter().enumerate() {
        for (j, a) in c.terms {
            gen[j] += a * lambda[i];
        }
    }
    gen
}

impl Coupling {
    /// A mesh: two-sided contact across a dead zone of half width `half_gap`.
    fn mesh(terms: [(usize, f64); 2], stiffness: f64, damping: f64, half_gap: f64) -> Self {
        Self {
            terms,
            stiffness,
            damping,
            half_gap,
            one_way: false,
            rest: 0.0,
        }
    }

    /// A one-way clutch: carries torque only while it drives the gear forward.
    fn sprag(terms: [(usize, f64); 2], stiffness: f64, damping: f64) -> Self {
        Self {
            terms,
            stiffness,
            damping,
            half_gap: 0.0,
            one_way: true,
            rest: 0.0,
        }
    }
}

/// The six couplings of the mechanism: two rack–pinion meshes, two sprags, two gear
/// meshes, for pinion radius `r_p`, drive-gear radius `r_d` and driven-gear radius `r_n`.
pub(super) fn mechanism_couplings(
    params: &CouplingParams,
    r_p: f64,
    r_d: f64,
    r_n: f64,
) -> [Coupling; 6] {
    let half = 0.5 * params.backlash_m;
    let (k_rack, c_rack) = (params.rack_stiffness_n_m, params.rack_damping_n_s_m);
    let (k_sprag, c_sprag) = (
        params.sprag_stiffness_n_m_rad,
        params.sprag_damping_n_m_s_rad,
    );
    let (k_gear, c_gear) = (params.gear_stiffness_n_m, params.gear_damping_n_s_m);
    [
        // Rack meshes: δ = l − r_p φ_up, δ = l + r_p φ_down.
        Coupling::mesh([(L, 1.0), (PU, -r_p)], k_rack, c_rack, half),
        Coupling::mesh([(L, 1.0), (PD, r_p)], k_rack, c_rack, half),
        // Sprags: ψ = φ_pinion − φ_drive (drive gear turns +y when driven).
        Coupling::sprag([(PU, 1.0), (DU, -1.0)], k_sprag, c_sprag),
        Coupling::sprag([(PD, 1.0), (DD, -1.0)], k_sprag, c_sprag),
        // Gear meshes: δ = R_d φ_drive − R_n θ.
        Coupling::mesh([(DU, r_d), (TH, -r_n)], k_gear, c_gear, half),
        Coupling::mesh([(DD, r_d), (TH, -r_n)], k_gear, c_gear, half),
    ]
}
