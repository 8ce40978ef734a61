//! The couplings Rapier has no joint for: rack–pinion and gear meshes with backlash,
//! and the one-way clutches, as implicit spring–dampers on joint coordinates.

use super::{CouplingParams, DD, DU, HC, HP, L, NQ, PD, PU, TH};
use crate::pto::MechanismLosses;

/// The couplings: two rack–pinion meshes, two sprags, two gear meshes, the end-stops,
/// and the HFW branch's rack mesh and gear mesh (inert without the branch).
pub(super) const COUPLINGS: usize = 9;
/// The index of the shaft's end-stops among the couplings.
pub(super) const END_STOP: usize = 6;
/// The HFW branch's rack–pinion mesh and its gear mesh.
pub(super) const HFW_RACK: usize = 7;
pub(super) const HFW_GEAR: usize = 8;
/// The meshes (couplings with teeth: impacts and penetration are judged on them) and
/// their names.
pub(super) const MESHES: [(usize, &str); 6] = [
    (0, "up-stroke rack–pinion"),
    (1, "down-stroke rack–pinion"),
    (4, "up-stroke drive–driven gear"),
    (5, "down-stroke drive–driven gear"),
    (HFW_RACK, "HFW rack–pinion"),
    (HFW_GEAR, "HFW gear"),
];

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
    /// Its change per unit of end speed above the start speed (the law's slope × h):
    /// the law is taken at the speed the coordinate has over the step.
    pub(super) slope: f64,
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
    /// Whether each friction's impulse is the one that stops its coordinate (else it
    /// slides at its bound).
    pub(super) stops: [bool; 2],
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

/// Gauss–Seidel sweeps per round before the active set is solved exactly.
const SWEEPS: usize = 2;
/// Rounds of sweeps and exact solves.
const ROUNDS: usize = 8;

/// Solves the couplings and frictions implicitly for a step of `h` from coordinates `q`
/// and the velocities `u_star` the explicit forces give.
///
/// Gauss–Seidel sweeps find which couplings are in contact (and on which side, with which
/// member receiving power), which clutch drags stop their slip and which frictions hold;
/// the linear system of that active set is then solved exactly ([`exact`]) and a sweep
/// checks it: if nothing moves, that is the solution. The chain rack–pinion–sprag–gear
/// couples a heavy buoy, light pinions and a heavy flywheel through stiff springs, so
/// sweeps alone converge slowly (hundreds per step at 5 ms), and a solve stopped early
/// leaves the meshes' forces wrong by a step-dependent amount. After [`ROUNDS`] rounds
/// without agreement the last sweeps' solution is kept. With `warm` (the last step's
/// solution) its active set is solved exactly first: when a sweep confirms it, as on most
/// steps, that is the solution, with no sweeps to find the set again.
pub(super) fn solve(
    couplings: &mut [Coupling; COUPLINGS],
    frictions: &[CoordinateFriction; 2],
    inertia: &[f64; NQ],
    q: &[f64; NQ],
    u_star: &[f64; NQ],
    h: f64,
    warm: Option<&Solution>,
) -> Solution {
    // Sprag ratchets: the rest angle follows a slipping clutch.
    for c in couplings.iter_mut() {
        if c.one_way {
            let psi = c.terms[0].1 * q[c.terms[0].0] + c.terms[1].1 * q[c.terms[1].0];
            if psi < c.rest {
                c.rest = psi;
            }
        }
    }
    // The last step's active set, solved exactly for this step (with the coefficients it
    // was applied with): most steps keep it, and then one sweep confirms it. Contacts
    // with a dead zone (backlash, end-stops) change side and last part of a step: while
    // one is in the set, the sweeps find it from rest.
    let start = warm
        .filter(|w| {
            couplings
                .iter()
                .zip(&w.lambda)
                .all(|(c, l)| c.half_gap == 0.0 || *l == 0.0)
        })
        .and_then(|w| exact(couplings, frictions, inertia, q, u_star, h, w));
    let (mut sol, mut du) = match start {
        Some(s) => {
            let du = velocity_changes(couplings, frictions, inertia, &s);
            (s, du)
        }
        None => {
            for c in couplings.iter_mut() {
                c.applied = [c.terms[0].1, c.terms[1].1];
            }
            (Solution::default(), [0.0; NQ])
        }
    };
    for round in 0..=ROUNDS {
        let mut converged = false;
        for _ in 0..SWEEPS {
            let change = sweep(
                couplings, frictions, inertia, q, u_star, h, &mut sol, &mut du,
            );
            if change <= tolerance(&sol) {
                converged = true;
                break;
            }
        }
        if converged || round == ROUNDS {
            break;
        }
        if let Some(exact) = exact(couplings, frictions, inertia, q, u_star, h, &sol) {
            sol = exact;
            du = velocity_changes(couplings, frictions, inertia, &sol);
        }
    }
    sol
}

/// The change of impulse below which a sweep has converged: 1e-12 of the largest
/// impulse, and at least 1e-12 N·s.
fn tolerance(sol: &Solution) -> f64 {
    let largest = sol
        .lambda
        .iter()
        .chain(&sol.drag)
        .chain(&sol.friction)
        .fold(1.0f64, |m, x| m.max(x.abs()));
    1e-12 * largest
}

/// One Gauss–Seidel sweep over the couplings and the frictions; returns the largest
/// change of an impulse.
#[allow(clippy::too_many_arguments)]
fn sweep(
    couplings: &mut [Coupling; COUPLINGS],
    frictions: &[CoordinateFriction; 2],
    inertia: &[f64; NQ],
    q: &[f64; NQ],
    u_star: &[f64; NQ],
    h: f64,
    sol: &mut Solution,
    du: &mut [f64; NQ],
) -> f64 {
    let mut change = 0.0f64;
    for (i, c) in couplings.iter_mut().enumerate() {
        let d = coupling_update(c, i, sol, inertia, q, u_star, du, h);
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
        let sliding = sliding_impulse(f, u_free, inertia[j]);
        let stops = stop.abs() <= f.hold.max(sliding);
        let (new, held) = if stops {
            (stop, f.hold > 0.0)
        } else {
            (-u_free.signum() * sliding, false)
        };
        sol.stops[k] = stops;
        sol.held[k] = held;
        sol.sticks[k] = held && (stop + inertia[j] * f.rate).abs() <= f.hold;
        let d = new - old;
        if d != 0.0 {
            du[j] += d / inertia[j];
            sol.friction[k] = new;
            change = change.max(d.abs());
        }
    }
    change
}

/// The magnitude of a sliding friction's impulse when its coordinate would end the step
/// at `u_free` without it: the law at the end speed |u_free| − P/m, linearised,
/// P = (slide + slope·(|u_free| − |rate|)) / (1 + slope/m), never negative.
fn sliding_impulse(f: &CoordinateFriction, u_free: f64, inertia: f64) -> f64 {
    if f.slope == 0.0 {
        return f.slide;
    }
    let den = 1.0 + f.slope / inertia;
    if den <= 0.0 {
        return f.slide;
    }
    ((f.slide + f.slope * (u_free.abs() - f.rate.abs())) / den).max(0.0)
}

/// The rates' changes Σ impulse × applied coefficient / inertia of a solution.
fn velocity_changes(
    couplings: &[Coupling; COUPLINGS],
    frictions: &[CoordinateFriction; 2],
    inertia: &[f64; NQ],
    sol: &Solution,
) -> [f64; NQ] {
    let gen = generalized(couplings, frictions, sol);
    let mut du = [0.0; NQ];
    for j in 0..NQ {
        du[j] = gen[j] / inertia[j];
    }
    du
}

/// Most unknowns of an active set: every coupling's impulse and both frictions.
const MAX_UNKNOWNS: usize = COUPLINGS + 2;

/// What an unknown of the exact solve is.
#[derive(Debug, Clone, Copy)]
enum Unknown {
    /// A coupling in contact, its spring pushing from the side of offset `offset`.
    Spring { coupling: usize, offset: f64 },
    /// An over-running clutch's drag that stops the slip (below its bound).
    DragStop { coupling: usize },
    /// A friction that stops its coordinate.
    Stop { friction: usize },
    /// A friction that slides, opposing an end rate of sign `sign`.
    Slide { friction: usize, sign: f64 },
}

/// The exact solution of the linear equations of the active set that the sweeps have
/// reached in `sol`: each coupling in contact keeps its side and applied coefficients,
/// each impulse at a bound (a saturated clutch drag, a sliding friction) keeps its value,
/// and the rest — springs, drags that stop a slip, frictions that stop their coordinate
/// — are solved for together. `None` if that system is singular.
fn exact(
    couplings: &[Coupling; COUPLINGS],
    frictions: &[CoordinateFriction; 2],
    inertia: &[f64; NQ],
    q: &[f64; NQ],
    u_star: &[f64; NQ],
    h: f64,
    sol: &Solution,
) -> Option<Solution> {
    let (unknowns, n, u_fixed) = active_set(couplings, frictions, inertia, u_star, h, sol);
    if n == 0 {
        return None;
    }
    // Column m: the rates' change per unit of unknown m.
    let column = |m: Unknown| -> [f64; NQ] {
        let mut col = [0.0; NQ];
        match m {
            Unknown::Spring { coupling, .. } | Unknown::DragStop { coupling } => {
                let c = &couplings[coupling];
                for (k, (j, _)) in c.terms.iter().enumerate() {
                    col[*j] += c.applied[k] / inertia[*j];
                }
            }
            Unknown::Stop { friction } | Unknown::Slide { friction, .. } => {
                let j = frictions[friction].coord;
                col[j] += 1.0 / inertia[j];
            }
        }
        col
    };
    let rate = |c: &Coupling, u: &[f64; NQ]| {
        c.terms[0].1 * u[c.terms[0].0] + c.terms[1].1 * u[c.terms[1].0]
    };
    // The rates at the sweeps' solution (for the contacts that last part of the step,
    // whose law is linearised there).
    let du_now = velocity_changes(couplings, frictions, inertia, sol);
    let mut u_now = *u_star;
    for j in 0..NQ {
        u_now[j] += du_now[j];
    }
    let mut a = [[0.0; MAX_UNKNOWNS]; MAX_UNKNOWNS];
    let mut b = [0.0; MAX_UNKNOWNS];
    let mut columns = [[0.0; NQ]; MAX_UNKNOWNS];
    for (m, col) in columns.iter_mut().enumerate().take(n) {
        *col = column(unknowns[m]);
    }
    for r in 0..n {
        match unknowns[r] {
            Unknown::Spring { coupling, offset } => {
                let c = &couplings[coupling];
                if c.half_gap > 0.0 {
                    // The contact law at the sweeps' rate, linearised: λ − m J·u₁ = λ₀ −
                    // m s₀ (exact for a contact that lasts the whole step).
                    let side = if offset > 0.0 { 1.0 } else { -1.0 };
                    let s0 = rate(c, &u_now);
                    let x0 = side * c.deflection(q) - c.half_gap;
                    let own = sol.lambda[coupling];
                    let w = weight(c, inertia, c.applied);
                    let r_free = side * (s0 - w * own);
                    let (_, slope, partial) =
                        contact_impulse(x0, r_free, w, h, c.stiffness, c.damping);
                    if partial {
                        for m in 0..n {
                            a[r][m] = -slope * rate(c, &columns[m]);
                        }
                        a[r][r] += 1.0;
                        b[r] = own - slope * s0 + slope * rate(c, &u_fixed);
                        continue;
                    }
                }
                // The whole step's law with J·(u + Δu) as the end rate:
                // λ + g J·Δu = −h k (δ − offset) − g J·u.
                let law = WholeStep::new(h, c.stiffness, c.damping);
                for m in 0..n {
                    a[r][m] = law.g * rate(c, &columns[m]);
                }
                a[r][r] += 1.0;
                b[r] = -law.hk * (c.deflection(q) - offset) - law.g * rate(c, &u_fixed);
            }
            Unknown::DragStop { coupling } => {
                // J·(u + Δu) = 0.
                let c = &couplings[coupling];
                for m in 0..n {
                    a[r][m] = rate(c, &columns[m]);
                }
                b[r] = -rate(c, &u_fixed);
            }
            Unknown::Stop { friction } => {
                let j = frictions[friction].coord;
                for m in 0..n {
                    a[r][m] = columns[m][j];
                }
                b[r] = -u_fixed[j];
            }
            Unknown::Slide { friction, sign } => {
                // P = −s (slide + slope (s u₁ − |rate|)), u₁ = u + Δu.
                let f = &frictions[friction];
                let j = f.coord;
                for m in 0..n {
                    a[r][m] = f.slope * columns[m][j];
                }
                a[r][r] += 1.0;
                b[r] = -sign * f.slide + sign * f.slope * f.rate.abs() - f.slope * u_fixed[j];
            }
        }
    }
    let x = solve_dense(&mut a, &mut b, n)?;
    Some(solution_of(
        couplings,
        frictions,
        inertia,
        h,
        sol,
        &unknowns[..n],
        &x,
    ))
}

/// The unknowns of the exact solve for the active set the sweeps reached in `sol`, how
/// many there are, and the rates with every impulse held at its bound (see [`exact`]).
fn active_set(
    couplings: &[Coupling; COUPLINGS],
    frictions: &[CoordinateFriction; 2],
    inertia: &[f64; NQ],
    u_star: &[f64; NQ],
    h: f64,
    sol: &Solution,
) -> ([Unknown; MAX_UNKNOWNS], usize, [f64; NQ]) {
    let mut unknowns = [Unknown::Stop { friction: 0 }; MAX_UNKNOWNS];
    let mut n = 0;
    // The rates with every impulse held at its bound.
    let mut u_fixed = *u_star;
    for (i, c) in couplings.iter().enumerate() {
        if sol.lambda[i] != 0.0 {
            let offset = if sol.lambda[i] < 0.0 {
                c.half_gap
            } else {
                -c.half_gap
            };
            unknowns[n] = Unknown::Spring {
                coupling: i,
                offset,
            };
            n += 1;
        } else if sol.drag[i] != 0.0 {
            if sol.drag[i] < c.drag * h {
                unknowns[n] = Unknown::DragStop { coupling: i };
                n += 1;
            } else {
                for (k, (j, _)) in c.terms.iter().enumerate() {
                    u_fixed[*j] += c.applied[k] * sol.drag[i] / inertia[*j];
                }
            }
        }
    }
    for (k, f) in frictions.iter().enumerate() {
        let value = sol.friction[k];
        if value == 0.0 && f.hold == 0.0 && f.slide == 0.0 {
            continue;
        }
        if sol.stops[k] {
            unknowns[n] = Unknown::Stop { friction: k };
            n += 1;
        } else if f.slope != 0.0 && value != 0.0 {
            unknowns[n] = Unknown::Slide {
                friction: k,
                sign: -value.signum(),
            };
            n += 1;
        } else {
            u_fixed[f.coord] += value / inertia[f.coord];
        }
    }
    (unknowns, n, u_fixed)
}

/// The solution of the exact solve: the `unknowns` take their values `x`, every impulse
/// held at its bound keeps the sweeps' value in `sol`.
fn solution_of(
    couplings: &[Coupling; COUPLINGS],
    frictions: &[CoordinateFriction; 2],
    inertia: &[f64; NQ],
    h: f64,
    sol: &Solution,
    unknowns: &[Unknown],
    x: &[f64; MAX_UNKNOWNS],
) -> Solution {
    let mut out = Solution {
        held: sol.held,
        stops: sol.stops,
        ..Solution::default()
    };
    for (i, c) in couplings.iter().enumerate() {
        if sol.lambda[i] == 0.0 && sol.drag[i] >= c.drag * h {
            out.drag[i] = sol.drag[i];
        }
    }
    for (k, f) in frictions.iter().enumerate() {
        out.friction[k] = sol.friction[k];
        let _ = f;
    }
    for (m, unknown) in unknowns.iter().enumerate() {
        match *unknown {
            Unknown::Spring { coupling, .. } => out.lambda[coupling] = x[m],
            Unknown::DragStop { coupling } => out.drag[coupling] = x[m],
            Unknown::Stop { friction } => {
                let f = &frictions[friction];
                out.friction[friction] = x[m];
                out.sticks[friction] =
                    out.held[friction] && (x[m] + inertia[f.coord] * f.rate).abs() <= f.hold;
            }
            Unknown::Slide { friction, .. } => out.friction[friction] = x[m],
        }
    }
    out
}

/// Solves the n×n system a·x = b in place (Gaussian elimination, partial pivoting);
/// `None` when a pivot vanishes against the matrix's scale.
fn solve_dense(
    a: &mut [[f64; MAX_UNKNOWNS]; MAX_UNKNOWNS],
    b: &mut [f64; MAX_UNKNOWNS],
    n: usize,
) -> Option<[f64; MAX_UNKNOWNS]> {
    let scale = a
        .iter()
        .take(n)
        .flat_map(|row| row.iter().take(n))
        .fold(0.0f64, |m, x| m.max(x.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() <= 1e-14 * scale {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let pivot_row = a[col];
        for row in col + 1..n {
            let f = a[row][col] / pivot_row[col];
            if f != 0.0 {
                for (x, p) in a[row][col..n].iter_mut().zip(&pivot_row[col..n]) {
                    *x -= f * p;
                }
                b[row] -= f * b[col];
            }
        }
    }
    let mut x = [0.0; MAX_UNKNOWNS];
    for row in (0..n).rev() {
        let mut acc = b[row];
        for k in row + 1..n {
            acc -= a[row][k] * x[k];
        }
        x[row] = acc / a[row][row];
    }
    x.iter().take(n).all(|v| v.is_finite()).then_some(x)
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
    let law = WholeStep::new(h, k, cd);
    let solve = |offset: f64, w: f64| -> f64 { law.impulse(delta - offset, ju0, w) };
    let mut new = 0.0;
    let mut applied = [a0, a1];
    if c.half_gap > 0.0 {
        // A dead zone: each side's contact for the part of the step it lasts.
        let bp = applied_terms(c, -1.0, u_now);
        let wp = weight(c, inertia, bp);
        let (qp, ..) = contact_impulse(delta - c.half_gap, ju0, wp, h, k, cd);
        if qp < 0.0 {
            new = qp;
            applied = bp;
        } else if !c.one_way {
            let bn = applied_terms(c, 1.0, u_now);
            let wn = weight(c, inertia, bn);
            let (qn, ..) = contact_impulse(-delta - c.half_gap, -ju0, wn, h, k, cd);
            if qn < 0.0 {
                new = -qn;
                applied = bn;
            }
        }
        return commit(c, i, sol, inertia, du, own, new, 0.0, applied);
    }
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
    commit(c, i, sol, inertia, du, own, new, drag, applied)
}

/// Sets coupling `i`'s impulse to `new` and its drag to `drag`, applied with `applied`,
/// updating the rates' changes; returns the change.
#[allow(clippy::too_many_arguments)]
fn commit(
    c: &mut Coupling,
    i: usize,
    sol: &mut Solution,
    inertia: &[f64; NQ],
    du: &mut [f64; NQ],
    own: f64,
    new: f64,
    drag: f64,
    applied: [f64; 2],
) -> f64 {
    let (j0, j1) = (c.terms[0].0, c.terms[1].0);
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

/// A spring–damper k x + c ẋ over a whole step of `h`, x taken linear over the step
/// (trapezoidal in x, the rate at the step's end): its impulse Q obeys
/// Q = −h·k·x₀ − g·r₁, g = h·(k·h/2 + c), with x₀ the deflection at the step's start and
/// r₁ its rate at the end. The one law that the sweeps, the exact solve and the contacts
/// apply.
#[derive(Debug, Clone, Copy)]
struct WholeStep {
    /// h·k (N·s/m).
    hk: f64,
    /// g = h·(k·h/2 + c) (N·s²/m).
    g: f64,
}

impl WholeStep {
    fn new(h: f64, k: f64, c: f64) -> Self {
        Self {
            hk: h * k,
            g: h * (0.5 * k * h + c),
        }
    }

    /// The impulse when the end rate is r₁ = r_free + w·Q.
    fn impulse(self, x0: f64, r_free: f64, w: f64) -> f64 {
        -(self.hk * x0 + self.g * r_free) / (1.0 + self.g * w)
    }
}

/// The impulse of a one-sided contact over a step of `h`, in its penetration coordinate
/// x (penetration x0 at the step's start, rate r_free without the impulse, r = r_free +
/// w·Q with it): the spring–damper k x + c ẋ integrated over the part of the step the
/// contact lasts, x taken linear over the step, so that the spring does exactly the
/// work its energy changes by (½k x₁² on entering, −½k x₀² on leaving) — a contact that
/// opened or closed inside the step is neither charged nor credited for the rest of it.
/// Returns the impulse Q ≤ 0 (it only pushes), dQ/dr at it, and whether the contact
/// lasted only part of the step.
fn contact_impulse(x0: f64, r_free: f64, w: f64, h: f64, k: f64, c: f64) -> (f64, f64, bool) {
    if k == 0.0 && c == 0.0 {
        return (0.0, 0.0, false);
    }
    if x0 >= 0.0 {
        // In contact at the start: the whole step, if it still pushes at its end.
        let law = WholeStep::new(h, k, c);
        let (g, q) = (law.g, law.impulse(x0, r_free, w));
        let r = r_free + w * q;
        let qa = 2.0 * k / w - c * c;
        if k * (x0 + h * r) + c * r >= 0.0 || qa <= 0.0 {
            return (q.min(0.0), -g, false);
        }
        // The force k x + c ẋ reaches zero inside the step, at t* = f0/(k|r|), f0 = k x0
        // + c r, and the contact lets go (its remaining spring energy is lost, as the
        // lumped model's bumper): Q = −f0 t*/2 = f0²/(2 k r) with r < 0, the negative
        // root of (2k/w − c²) r² − 2k (r_free/w + c x0) r − k² x0² = 0.
        let qb = -2.0 * k * (r_free / w + c * x0);
        let qc = -k * k * x0 * x0;
        let r = (-qb - (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        let f0 = k * x0 + c * r;
        if !(r < 0.0 && f0 > 0.0) {
            return (0.0, 0.0, true);
        }
        let q = (r - r_free) / w;
        return (q.min(0.0), f0 * (c * r - k * x0) / (2.0 * k * r * r), true);
    }
    if x0 + h * r_free <= 0.0 {
        return (0.0, 0.0, false);
    }
    // Entering inside the step: Q = −k y²/(2r) − c y with y = x0 + h r the end
    // penetration, a quadratic in y.
    let hw = h * w;
    let qa = 1.0 / hw + 0.5 * k * h + c;
    let qb = -2.0 * x0 / hw - r_free / w - c * x0;
    let qc = x0 * x0 / hw + r_free * x0 / w;
    let y = (-qb + (qb * qb - 4.0 * qa * qc).max(0.0).sqrt()) / (2.0 * qa);
    let r = (y - x0) / h;
    if r.is_nan() || r <= 0.0 {
        return (0.0, 0.0, true);
    }
    let q = (r - r_free) / w;
    let slope = -k * (2.0 * y * h * r - y * y) / (2.0 * r * r) - c * h;
    (q.min(0.0), slope, true)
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
    pub(super) fn mesh(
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
            None => Self::inert(),
        }
    }

    /// A coupling that never acts (a part the mechanism does not have): no stiffness, a
    /// dead zone no motion leaves, on the shaft coordinate alone.
    pub(super) fn inert() -> Self {
        Self::mesh([(L, 1.0), (L, 0.0)], 0.0, 0.0, f64::MAX, 1.0)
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
        Coupling::inert(),
        Coupling::inert(),
    ]
}

/// Gives the couplings [`mechanism_couplings`] and [`hfw_couplings`] made the mesh
/// efficiencies and clutch drag of `losses` (a change of the losses during a run; each
/// coupling keeps its state: rest angle, side, deflection).
pub(super) fn set_losses(couplings: &mut [Coupling; COUPLINGS], losses: &MechanismLosses) {
    for (i, c) in couplings.iter_mut().enumerate() {
        if c.stiffness == 0.0 && c.damping == 0.0 {
            continue; // inert: the HFW branch's meshes without the branch
        }
        match i {
            0 | 1 | HFW_RACK => c.efficiency = losses.rack_mesh_efficiency,
            4 | 5 | HFW_GEAR => c.efficiency = losses.gear_mesh_efficiency,
            2 | 3 => c.drag = losses.clutch_drag_torque_n_m,
            _ => {}
        }
    }
}

/// The HFW branch's couplings: its pinion (radius `r_h`) on the rack, and its gear
/// (radius `r_g`) on the chamber's driven gear (radius `r_c`), with the PTO's mesh
/// stiffness, damping, backlash and efficiencies.
pub(super) fn hfw_couplings(
    params: &CouplingParams,
    losses: &MechanismLosses,
    (r_h, r_g, r_c): (f64, f64, f64),
) -> [Coupling; 2] {
    let half = 0.5 * params.backlash_m;
    [
        // δ = l − r_h φ_h (on the rack's +x side, as pinion_up).
        Coupling::mesh(
            [(L, 1.0), (HP, -r_h)],
            params.rack_stiffness_n_m,
            params.rack_damping_n_s_m,
            half,
            losses.rack_mesh_efficiency,
        ),
        // δ = R_g φ_h − R_c θ_c (the chamber turns about −y, as the output shaft).
        Coupling::mesh(
            [(HP, r_g), (HC, -r_c)],
            params.gear_stiffness_n_m,
            params.gear_damping_n_s_m,
            half,
            losses.gear_mesh_efficiency,
        ),
    ]
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// −∫ (k x + c ẋ) over the part of [0, h] where x = x0 + r t > 0 and the force
    /// pushes, by quadrature.
    fn integrated(x0: f64, r: f64, h: f64, k: f64, c: f64) -> f64 {
        let n = 200_000;
        let dt = h / n as f64;
        (0..n)
            .map(|i| {
                let x = x0 + r * (i as f64 + 0.5) * dt;
                let f = k * x + c * r;
                if x > 0.0 && f > 0.0 {
                    -f * dt
                } else {
                    0.0
                }
            })
            .sum()
    }

    /// Entering, staying in and leaving inside a step: the impulse is the spring–damper's
    /// force integrated over the part of the step the contact lasts (the penetration
    /// linear at the rate the impulse leaves), and it changes the rate by w·Q.
    #[test]
    fn a_contacts_impulse_is_its_force_over_the_time_it_lasts() {
        let (h, k, w) = (5e-3, 1e6, 1.0 / 800.0);
        for (x0, r_free, c) in [
            (-1e-4, 0.2, 5000.0), // enters
            (-1e-3, 0.5, 0.0),    // enters late
            (2e-4, 0.1, 5000.0),  // stays in
            (1e-4, -0.3, 0.0),    // leaves early
            (5e-5, -0.05, 0.0),   // leaves
        ] {
            let (q, slope, partial) = contact_impulse(x0, r_free, w, h, k, c);
            let r = r_free + w * q;
            let expected = integrated(x0, r, h, k, c);
            assert!(
                (q - expected).abs() <= 1e-4 * expected.abs().max(1e-9),
                "x0 {x0}, r_free {r_free}: {q} vs {expected}"
            );
            assert!(q < 0.0, "{q}");
            assert_eq!(partial, x0 < 0.0 || k * (x0 + h * r) + c * r < 0.0);
            // The slope is the derivative of the law at the rate found (the same integral
            // over the contact's segment of the step, in closed form).
            let law = |r: f64| {
                let t_zero = if r != 0.0 { -x0 / r } else { f64::INFINITY };
                // Moving out, the force k x + c r returns to zero at t_f.
                let t_f = -(k * x0 + c * r) / (k * r);
                let (ta, tb) = if x0 > 0.0 {
                    (0.0, if r < 0.0 { t_f.min(h) } else { h })
                } else {
                    (t_zero.clamp(0.0, h), h)
                };
                let (xa, xb) = (x0 + r * ta, x0 + r * tb);
                -(k * 0.5 * (xa + xb) + c * r) * (tb - ta)
            };
            let dr = 1e-7 * r.abs().max(1e-3);
            let numeric = (law(r + dr) - law(r - dr)) / (2.0 * dr);
            assert!(
                (slope - numeric).abs() <= 1e-5 * numeric.abs(),
                "x0 {x0}: slope {slope} vs {numeric}"
            );
        }
        // Apart and staying apart, or not reaching: nothing.
        assert_eq!(contact_impulse(-1e-3, 0.1, w, h, k, 0.0).0, 0.0);
        assert_eq!(contact_impulse(-1e-3, -0.1, w, h, k, 0.0).0, 0.0);
    }

    /// The dense solve reproduces a system it is given, and refuses a singular one.
    #[test]
    fn the_dense_solve_solves_and_refuses_singular_systems() {
        let mut a = [[0.0; MAX_UNKNOWNS]; MAX_UNKNOWNS];
        let mut b = [0.0; MAX_UNKNOWNS];
        let n = 4;
        let m = [
            [4.0, 1.0, 0.0, 2.0],
            [1.0, 3.0, 1e6, 0.0],
            [0.0, 1.0, 2.0, 1.0],
            [2.0, 0.0, 1.0, 5.0],
        ];
        let x_true = [1.0, -2.0, 3e-6, 0.5];
        for i in 0..n {
            a[i][..n].copy_from_slice(&m[i]);
            b[i] = (0..n).map(|j| m[i][j] * x_true[j]).sum();
        }
        let x = solve_dense(&mut a, &mut b, n).unwrap();
        for i in 0..n {
            assert!((x[i] - x_true[i]).abs() < 1e-9, "{x:?}");
        }
        let mut a = [[0.0; MAX_UNKNOWNS]; MAX_UNKNOWNS];
        let mut b = [1.0; MAX_UNKNOWNS];
        a[0][0] = 1.0;
        a[0][1] = 2.0;
        a[1][0] = 2.0;
        a[1][1] = 4.0;
        assert!(solve_dense(&mut a, &mut b, 2).is_none());
    }
}
