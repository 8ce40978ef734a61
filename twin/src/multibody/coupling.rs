//! The couplings Rapier has no joint for: rack–pinion and gear meshes with backlash,
//! and the one-way clutches, as implicit spring–dampers on joint coordinates.

use super::{CouplingParams, DD, DU, L, NQ, PD, PU, TH};
use crate::pto::MechanismLosses;

/// The couplings: two rack–pinion meshes, two sprags, two gear meshes, the end-stops.
pub(super) const COUPLINGS: usize = 7;
/// The index of the shaft's end-stops among the couplings.
pub(super) const END_STOP: usize = 6;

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
    /// Tooth efficiency η of a mesh: the member that receives power gets η × the impulse.
    pub(super) efficiency: f64,
    /// Drag torque of a one-way clutch while it over-runs (T_sd).
    pub(super) drag: f64,
    /// The coefficients the last solve applied its impulse with (J, with η on the
    /// receiving member of a mesh that transmits).
    pub(super) applied: [f64; 2],
}

/// An implicit, bounded friction on one joint coordinate: it holds the coordinate at
/// rest while the impulse that stops it is within `hold`, else it opposes the motion
/// with `slide` (impulses over the step).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct CoordinateFriction {
    /// The coordinate.
    pub(super) coord: usize,
    /// Largest impulse that holds it (break-away × h).
    pub(super) hold: f64,
    /// Impulse magnitude while it slides (the law at the step-start speed × h).
    pub(super) slide: f64,
    /// The coordinate's rate at the step's start.
    pub(super) rate: f64,
}

/// What one implicit solve gives: the couplings' spring impulses, the clutches' drag
/// impulses (on the same deflection), the frictions' impulses, whether each holds its
/// coordinate, and whether it sticks: held, and the forces alone (without the momentum
/// the coordinate had) within the holding force — not a reversal passing through rest.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Solution {
    pub(super) lambda: [f64; COUPLINGS],
    pub(super) drag: [f64; COUPLINGS],
    pub(super) friction: [f64; 2],
    pub(super) held: [bool; 2],
    pub(super) sticks: [bool; 2],
}

/// The member of a mesh that receives power from an impulse of sign `sign` (its
/// generalized impulse has the sign of its velocity), when exactly one does.
fn receiver(c: &Coupling, sign: f64, u: [f64; 2]) -> Option<usize> {
    let gets = |k: usize| c.terms[k].1 * sign * u[k] > 0.0;
    match (gets(0), gets(1)) {
        (true, false) => Some(0),
        (false, true) => Some(1),
        _ => None,
    }
}

/// The coefficients an impulse of sign `sign` acts with on a mesh whose members move
/// with velocities `u`.
fn applied_terms(c: &Coupling, sign: f64, u: [f64; 2]) -> [f64; 2] {
    let mut b = [c.terms[0].1, c.terms[1].1];
    if c.efficiency != 1.0 {
        if let Some(r) = receiver(c, sign, u) {
            b[r] *= c.efficiency;
        }
    }
    b
}

/// J M⁻¹ bᵀ: the rate of the deflection per unit impulse applied with coefficients `b`.
fn weight(c: &Coupling, inertia: &[f64; NQ], b: [f64; 2]) -> f64 {
    if b[0] == c.terms[0].1 && b[1] == c.terms[1].1 {
        c.terms[0].1.powi(2) / inertia[c.terms[0].0] + c.terms[1].1.powi(2) / inertia[c.terms[1].0]
    } else {
        c.terms[0].1 * b[0] / inertia[c.terms[0].0] + c.terms[1].1 * b[1] / inertia[c.terms[1].0]
    }
}

/// Solves the couplings and frictions implicitly for a step of `h` from coordinates `q`
/// and the velocities `u_star` the explicit forces give (Gauss–Seidel).
pub(super) fn solve(
    couplings: &mut [Coupling; COUPLINGS],
    frictions: &[CoordinateFriction; 2],
    inertia: &[f64; NQ],
    q: &[f64; NQ],
    u_star: &[f64; NQ],
    h: f64,
) -> Solution {
    // Sprag ratchets: the rest angle follows a slipping clutch.
    for c in couplings.iter_mut() {
        c.applied = [c.terms[0].1, c.terms[1].1];
        if c.one_way {
            let psi = c.terms[0].1 * q[c.terms[0].0] + c.terms[1].1 * q[c.terms[1].0];
            if psi < c.rest {
                c.rest = psi;
            }
        }
    }
    let mut sol = Solution::default();
    let mut du = [0.0; NQ];
    for _ in 0..12 {
        let mut change = 0.0f64;
        for (i, c) in couplings.iter_mut().enumerate() {
            let d = coupling_update(c, i, &mut sol, inertia, q, u_star, &mut du, h);
            change = change.max(d);
        }
        for (k, f) in frictions.iter().enumerate() {
            if f.hold == 0.0 && f.slide == 0.0 {
                continue;
            }
            let j = f.coord;
            let old = sol.friction[k];
            let u_free = u_star[j] + du[j] - old / inertia[j];
            let stop = -inertia[j] * u_free;
            let (new, held) = if stop.abs() <= f.hold.max(f.slide) {
                (stop, f.hold > 0.0)
            } else {
                (-u_free.signum() * f.slide, false)
            };
            sol.held[k] = held;
            sol.sticks[k] = held && (stop + inertia[j] * f.rate).abs() <= f.hold;
            let d = new - old;
            if d != 0.0 {
                du[j] += d / inertia[j];
                sol.friction[k] = new;
                change = change.max(d.abs());
            }
        }
        if change < 1e-12 {
            break;
        }
    }
    sol
}

/// One Gauss–Seidel update of coupling `i`; returns the change of its impulses.
#[allow(clippy::too_many_arguments)]
fn coupling_update(
    c: &mut Coupling,
    i: usize,
    sol: &mut Solution,
    inertia: &[f64; NQ],
    q: &[f64; NQ],
    u_star: &[f64; NQ],
    du: &mut [f64; NQ],
    h: f64,
) -> f64 {
    let (j0, a0) = c.terms[0];
    let (j1, a1) = c.terms[1];
    let delta = a0 * q[j0] + a1 * q[j1] - c.rest;
    let own = sol.lambda[i] + sol.drag[i];
    // Velocities of the members without this coupling's own current impulses.
    let u0 = [
        u_star[j0] + du[j0] - c.applied[0] * own / inertia[j0],
        u_star[j1] + du[j1] - c.applied[1] * own / inertia[j1],
    ];
    let ju0 = a0 * u0[0] + a1 * u0[1];
    // Which member receives power is judged on the velocities with every impulse so
    // far (at convergence, the end-of-step velocities the losses are booked with).
    let u_now = [u_star[j0] + du[j0], u_star[j1] + du[j1]];
    let k = c.stiffness;
    let cd = c.damping;
    let solve = |offset: f64, w: f64| -> f64 {
        -h * (k * (delta - offset) + (0.5 * k * h + cd) * ju0) / (1.0 + h * (0.5 * k * h + cd) * w)
    };
    let mut new = 0.0;
    let mut applied = [a0, a1];
    // Compression beyond +gap (pushes δ back: λ < 0).
    let bp = applied_terms(c, -1.0, u_now);
    let wp = weight(c, inertia, bp);
    let lp = solve(c.half_gap, wp);
    let end_p = delta + h * (ju0 + wp * lp);
    if 0.5 * (delta + end_p) > c.half_gap && lp < 0.0 {
        new = lp;
        applied = bp;
    } else if !c.one_way {
        let bn = applied_terms(c, 1.0, u_now);
        let wn = weight(c, inertia, bn);
        let ln = solve(-c.half_gap, wn);
        let end_n = delta + h * (ju0 + wn * ln);
        if 0.5 * (delta + end_n) < -c.half_gap && ln > 0.0 {
            new = ln;
            applied = bn;
        }
    }
    // An over-running clutch (slipping backwards, carrying nothing) drags, bounded by
    // T_sd·h, never reversing the slip.
    let mut drag = 0.0;
    if c.one_way && new == 0.0 && c.drag > 0.0 && ju0 < 0.0 {
        let w = weight(c, inertia, applied);
        drag = (-ju0 / w).min(c.drag * h);
    }
    let total = new + drag;
    let d = (new - sol.lambda[i]).abs() + (drag - sol.drag[i]).abs();
    if applied == c.applied && total != own {
        du[j0] += applied[0] * (total - own) / inertia[j0];
        du[j1] += applied[1] * (total - own) / inertia[j1];
        sol.lambda[i] = new;
        sol.drag[i] = drag;
    } else if applied != c.applied {
        du[j0] += (applied[0] * total - c.applied[0] * own) / inertia[j0];
        du[j1] += (applied[1] * total - c.applied[1] * own) / inertia[j1];
        c.applied = applied;
        sol.lambda[i] = new;
        sol.drag[i] = drag;
    }
    d
}

impl Coupling {
    /// The coupling's generalized deflection J·q − rest at coordinates `q`.
    pub(super) fn deflection(&self, q: &[f64; NQ]) -> f64 {
        self.terms[0].1 * q[self.terms[0].0] + self.terms[1].1 * q[self.terms[1].0] - self.rest
    }

    /// Energy in the coupling's spring at coordinates `q` (beyond the dead zone).
    pub(super) fn spring_energy_j(&self, q: &[f64; NQ]) -> f64 {
        let delta = self.deflection(q);
        let x = if delta > self.half_gap {
            delta - self.half_gap
        } else if delta < -self.half_gap && !self.one_way {
            delta + self.half_gap
        } else {
            0.0
        };
        0.5 * self.stiffness * x * x
    }
}

/// The generalized impulse on each coordinate, Σ_c (λ_c + drag_c) b_cj, plus the
/// frictions'.
pub(super) fn generalized(
    couplings: &[Coupling; COUPLINGS],
    frictions: &[CoordinateFriction; 2],
    sol: &Solution,
) -> [f64; NQ] {
    let mut gen = [0.0; NQ];
    for (i, c) in couplings.iter().enumerate() {
        let total = sol.lambda[i] + sol.drag[i];
        for (k, (j, _)) in c.terms.iter().enumerate() {
            gen[*j] += c.applied[k] * total;
        }
    }
    for (k, f) in frictions.iter().enumerate() {
        gen[f.coord] += sol.friction[k];
    }
    gen
}

impl Coupling {
    /// A mesh: two-sided contact across a dead zone of half width `half_gap`.
    fn mesh(
        terms: [(usize, f64); 2],
        stiffness: f64,
        damping: f64,
        half_gap: f64,
        efficiency: f64,
    ) -> Self {
        Self {
            terms,
            stiffness,
            damping,
            half_gap,
            one_way: false,
            rest: 0.0,
            efficiency,
            drag: 0.0,
            applied: [terms[0].1, terms[1].1],
        }
    }

    /// The shaft's end-stops ([`crate::pto::EndStops`]): a two-sided spring–damper on
    /// the shaft coordinate across a dead zone of the stroke, which only pushes. `None`:
    /// an unlimited stroke (no stiffness, and a dead zone no motion leaves).
    pub(super) fn end_stop(stops: Option<crate::pto::EndStops>) -> Self {
        let terms = [(L, 1.0), (L, 0.0)];
        match stops {
            Some(e) => Self::mesh(terms, e.stiffness_n_m, e.damping_n_s_m, e.stroke_m, 1.0),
            None => Self::mesh(terms, 0.0, 0.0, f64::MAX, 1.0),
        }
    }

    /// A one-way clutch: carries torque only while it drives the gear forward.
    fn sprag(terms: [(usize, f64); 2], stiffness: f64, damping: f64, drag: f64) -> Self {
        Self {
            terms,
            stiffness,
            damping,
            half_gap: 0.0,
            one_way: true,
            rest: 0.0,
            efficiency: 1.0,
            drag,
            applied: [terms[0].1, terms[1].1],
        }
    }
}

/// The couplings of the mechanism: two rack–pinion meshes, two sprags, two gear
/// meshes and the shaft's end-stops (none until the scenario's are set), for pinion radius `r_p`, drive-gear radius `r_d` and driven-gear radius `r_n`,
/// with the mesh efficiencies and clutch drag of `losses`.
pub(super) fn mechanism_couplings(
    params: &CouplingParams,
    losses: &MechanismLosses,
    r_p: f64,
    r_d: f64,
    r_n: f64,
) -> [Coupling; COUPLINGS] {
    let (eta_r, eta_g) = (losses.rack_mesh_efficiency, losses.gear_mesh_efficiency);
    let t_sd = losses.clutch_drag_torque_n_m;
    let half = 0.5 * params.backlash_m;
    let (k_rack, c_rack) = (params.rack_stiffness_n_m, params.rack_damping_n_s_m);
    let (k_sprag, c_sprag) = (
        params.sprag_stiffness_n_m_rad,
        params.sprag_damping_n_m_s_rad,
    );
    let (k_gear, c_gear) = (params.gear_stiffness_n_m, params.gear_damping_n_s_m);
    [
        // Rack meshes: δ = l − r_p φ_up, δ = l + r_p φ_down.
        Coupling::mesh([(L, 1.0), (PU, -r_p)], k_rack, c_rack, half, eta_r),
        Coupling::mesh([(L, 1.0), (PD, r_p)], k_rack, c_rack, half, eta_r),
        // Sprags: ψ = φ_pinion − φ_drive (drive gear turns +y when driven).
        Coupling::sprag([(PU, 1.0), (DU, -1.0)], k_sprag, c_sprag, t_sd),
        Coupling::sprag([(PD, 1.0), (DD, -1.0)], k_sprag, c_sprag, t_sd),
        // Gear meshes: δ = R_d φ_drive − R_n θ.
        Coupling::mesh([(DU, r_d), (TH, -r_n)], k_gear, c_gear, half, eta_g),
        Coupling::mesh([(DD, r_d), (TH, -r_n)], k_gear, c_gear, half, eta_g),
        Coupling::end_stop(None),
    ]
}
