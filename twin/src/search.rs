//! Bounded search of one parameter: Brent's method (golden-section steps, parabolic
//! steps when they are trustworthy) on a closed interval, the form of Brent (1973),
//! *Algorithms for Minimization without Derivatives*, ch. 5, as scipy's `fminbound`
//! has it. Pure and generic over the objective, so it is tested on functions with known
//! optima; the sweep's optimum load and `wec optimize` pass it a figure of a run.
//!
//! (The calibration's [`crate::validation::optimise`] searches several parameters at
//! once with a compass search; for one parameter Brent needs far fewer evaluations.)

use serde::Serialize;

/// How precisely to search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScalarOptions {
    /// Stop when the optimum is bracketed within this fraction of |x| …
    pub relative_tolerance: f64,
    /// … plus this absolute width.
    pub absolute_tolerance: f64,
    /// At most this many evaluations (bounds included).
    pub max_evaluations: usize,
    /// Also evaluate the two bounds, so that an optimum at a bound is found exactly
    /// (Brent's method itself only approaches a bound to within the tolerance).
    pub evaluate_bounds: bool,
}

impl Default for ScalarOptions {
    fn default() -> Self {
        Self {
            relative_tolerance: 1e-3,
            absolute_tolerance: 1e-12,
            max_evaluations: 100,
            evaluate_bounds: false,
        }
    }
}

/// The best point a search found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScalarOptimum {
    /// The parameter.
    pub x: f64,
    /// The objective there.
    pub value: f64,
    /// Evaluations spent.
    pub evaluations: usize,
    /// Every point evaluated, in order: (x, objective).
    pub points: Vec<(f64, f64)>,
}

/// The minimum of `f` on `[lo, hi]` by Brent's bounded method. An objective that is not
/// unimodal on the interval gives a local minimum. The result is the best point
/// evaluated; an error of `f` ends the search with it.
pub fn minimise_bounded<E>(
    f: &mut dyn FnMut(f64) -> Result<f64, E>,
    lo: f64,
    hi: f64,
    options: ScalarOptions,
) -> Result<ScalarOptimum, E> {
    let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let mut points: Vec<(f64, f64)> = Vec::new();
    let budget = options.max_evaluations.max(1);
    if options.evaluate_bounds {
        points.push((a, f(a)?));
        if b > a {
            points.push((b, f(b)?));
        }
    }
    if b > a && points.len() < budget {
        let x = a + GOLDEN * (b - a);
        let fx = f(x)?;
        points.push((x, fx));
        let start = Start {
            bracket: [a, b],
            x: (x, fx),
            w: (x, fx),
            v: (x, fx),
            e: 0.0,
        };
        brent(f, start, options, &mut points)?;
    } else if points.is_empty() {
        points.push((a, f(a)?));
    }
    Ok(best_of(points))
}

/// The minimum of `f` on `[a, b]` from three points already evaluated, `a < x < b` with
/// `f(x) ≤ f(a), f(b)` (e.g. the best point of a grid and its neighbours): Brent's
/// method starts from the parabola through them instead of a golden-section point, so a
/// smooth minimum takes a few evaluations. The three points count as evaluated (not in
/// `evaluations`; they are in `points`).
pub fn minimise_bracketed<E>(
    f: &mut dyn FnMut(f64) -> Result<f64, E>,
    [(a, fa), (x, fx), (b, fb)]: [(f64, f64); 3],
    options: ScalarOptions,
) -> Result<ScalarOptimum, E> {
    let mut points = vec![(a, fa), (x, fx), (b, fb)];
    if a < x && x < b && fx <= fa && fx <= fb {
        let (w, v) = if fa <= fb {
            ((a, fa), (b, fb))
        } else {
            ((b, fb), (a, fa))
        };
        let start = Start {
            bracket: [a, b],
            x: (x, fx),
            w,
            v,
            // As if the last steps had spanned the bracket: the first step may be the
            // parabola's.
            e: b - a,
        };
        let budget = ScalarOptions {
            max_evaluations: options.max_evaluations.saturating_add(3),
            ..options
        };
        brent(f, start, budget, &mut points)?;
    }
    let mut m = best_of(points);
    m.evaluations = m.evaluations.saturating_sub(3);
    Ok(m)
}

/// The golden section, (3 − √5)/2.
const GOLDEN: f64 = 0.381_966_011_250_105_1;

/// Where Brent's iteration starts: the bracket, the best point x, the second best w,
/// the previous w, and the length of the step before last.
struct Start {
    bracket: [f64; 2],
    x: (f64, f64),
    w: (f64, f64),
    v: (f64, f64),
    e: f64,
}

/// Brent's iteration from `start`, every evaluation appended to `points` (at most
/// `options.max_evaluations` points in all).
fn brent<E>(
    f: &mut dyn FnMut(f64) -> Result<f64, E>,
    start: Start,
    options: ScalarOptions,
    points: &mut Vec<(f64, f64)>,
) -> Result<(), E> {
    let budget = options.max_evaluations.max(1);
    let tol_of =
        |x: f64| options.relative_tolerance * x.abs() + options.absolute_tolerance.max(0.0) / 3.0;
    let [mut a, mut b] = start.bracket;
    let ((mut x, mut fx), (mut w, mut fw), (mut v, mut fv)) = (start.x, start.w, start.v);
    let (mut d, mut e) = (0.0f64, start.e);
    let mut xm = 0.5 * (a + b);
    let mut tol1 = tol_of(x);
    while (x - xm).abs() > 2.0 * tol1 - 0.5 * (b - a) && points.len() < budget {
        let mut golden_step = true;
        if e.abs() > tol1 {
            // Parabola through x, w, v.
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let e_prev = e;
            e = d;
            if p.abs() < (0.5 * q * e_prev).abs() && p > q * (a - x) && p < q * (b - x) {
                golden_step = false;
                d = p / q;
                let u = x + d;
                if u - a < 2.0 * tol1 || b - u < 2.0 * tol1 {
                    d = if xm >= x { tol1 } else { -tol1 };
                }
            }
        }
        if golden_step {
            e = if x >= xm { a - x } else { b - x };
            d = GOLDEN * e;
        }
        let step = if d >= 0.0 {
            d.abs().max(tol1)
        } else {
            -d.abs().max(tol1)
        };
        let u = x + step;
        let fu = f(u)?;
        points.push((u, fu));
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv) = (w, fw);
            (w, fw) = (x, fx);
            (x, fx) = (u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv) = (w, fw);
                (w, fw) = (u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
        xm = 0.5 * (a + b);
        tol1 = tol_of(x);
    }
    Ok(())
}

/// The best of the points (the first of equals, so the result does not depend on the
/// order of equal values).
fn best_of(points: Vec<(f64, f64)>) -> ScalarOptimum {
    let mut best = points[0];
    for p in &points[1..] {
        if p.1 < best.1 {
            best = *p;
        }
    }
    ScalarOptimum {
        x: best.0,
        value: best.1,
        evaluations: points.len(),
        points,
    }
}

/// The maximum of `f` on `[lo, hi]` ([`minimise_bounded`] of −f; values reported as f).
pub fn maximise_bounded<E>(
    f: &mut dyn FnMut(f64) -> Result<f64, E>,
    lo: f64,
    hi: f64,
    options: ScalarOptions,
) -> Result<ScalarOptimum, E> {
    let mut neg = |x: f64| f(x).map(|v| -v);
    let m = minimise_bounded(&mut neg, lo, hi, options)?;
    Ok(ScalarOptimum {
        x: m.x,
        value: -m.value,
        evaluations: m.evaluations,
        points: m.points.into_iter().map(|(x, v)| (x, -v)).collect(),
    })
}

/// The maximum of `f` from a bracket of three points ([`minimise_bracketed`] of −f;
/// values as f): `f(x) ≥ f(a), f(b)`.
pub fn maximise_bracketed<E>(
    f: &mut dyn FnMut(f64) -> Result<f64, E>,
    [(a, fa), (x, fx), (b, fb)]: [(f64, f64); 3],
    options: ScalarOptions,
) -> Result<ScalarOptimum, E> {
    let mut neg = |x: f64| f(x).map(|v| -v);
    let m = minimise_bracketed(&mut neg, [(a, -fa), (x, -fx), (b, -fb)], options)?;
    Ok(ScalarOptimum {
        x: m.x,
        value: -m.value,
        evaluations: m.evaluations,
        points: m.points.into_iter().map(|(x, v)| (x, -v)).collect(),
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn ok(f: impl Fn(f64) -> f64) -> impl FnMut(f64) -> Result<f64, ()> {
        move |x| Ok(f(x))
    }

    #[test]
    fn finds_the_vertex_of_a_parabola_to_the_tolerance() {
        let options = ScalarOptions::default();
        let mut f = ok(|x| 3.0 * (x - 0.37).powi(2) - 1.0);
        let m = minimise_bounded(&mut f, 0.1, 0.9, options).unwrap();
        assert!((m.x - 0.37).abs() <= 2e-3 * 0.37, "{m:?}");
        assert!((m.value + 1.0).abs() < 1e-5);
        // A parabola is what the parabolic steps fit exactly: few evaluations.
        assert!(m.evaluations <= 12, "{}", m.evaluations);
        assert_eq!(m.evaluations, m.points.len());
        assert!(m.points.iter().all(|(x, _)| (0.1..=0.9).contains(x)));
    }

    #[test]
    fn tightens_with_the_tolerance() {
        let mut f = ok(|x: f64| (x - 2.5).powi(2) + 0.1 * (x - 2.5).powi(4));
        let coarse = ScalarOptions {
            relative_tolerance: 1e-2,
            ..ScalarOptions::default()
        };
        let fine = ScalarOptions {
            relative_tolerance: 1e-7,
            ..ScalarOptions::default()
        };
        let a = minimise_bounded(&mut f, 0.0, 10.0, coarse).unwrap();
        let b = minimise_bounded(&mut f, 0.0, 10.0, fine).unwrap();
        assert!((a.x - 2.5).abs() < 2.5 * 2e-2, "{a:?}");
        assert!((b.x - 2.5).abs() < 2.5 * 2e-7, "{b:?}");
        assert!(b.evaluations > a.evaluations);
    }

    #[test]
    fn maximises_a_peak_with_a_kink() {
        // Not differentiable at the peak: golden-section steps still close in on it.
        let mut f = ok(|x: f64| 5.0 - (x - 0.62).abs());
        let m = maximise_bounded(&mut f, 0.2, 1.0, ScalarOptions::default()).unwrap();
        assert!((m.x - 0.62).abs() <= 3e-3 * 0.62, "{m:?}");
        assert!((m.value - (5.0 - (m.x - 0.62).abs())).abs() < 1e-15);
        assert!(m.value > 4.99);
    }

    #[test]
    fn an_optimum_at_a_bound_is_approached_and_found_with_the_bounds() {
        // Increasing on [1, 2]: the minimum is the lower bound.
        let mut f = ok(|x: f64| (x - 0.5).powi(2));
        let plain = minimise_bounded(&mut f, 1.0, 2.0, ScalarOptions::default()).unwrap();
        assert!(plain.x > 1.0 && plain.x - 1.0 < 5e-3, "{plain:?}");
        let with = ScalarOptions {
            evaluate_bounds: true,
            ..ScalarOptions::default()
        };
        let exact = minimise_bounded(&mut f, 1.0, 2.0, with).unwrap();
        assert_eq!(exact.x, 1.0);
        assert_eq!(exact.value, 0.25);
        // Reversed bounds are the same interval.
        let swapped = minimise_bounded(&mut f, 2.0, 1.0, with).unwrap();
        assert_eq!(swapped.x, 1.0);
    }

    #[test]
    fn respects_the_budget_and_passes_errors_on() {
        let mut calls = 0;
        let mut f = |x: f64| -> Result<f64, String> {
            calls += 1;
            Ok(x.sin())
        };
        let tight = ScalarOptions {
            relative_tolerance: 0.0,
            absolute_tolerance: 0.0,
            max_evaluations: 7,
            evaluate_bounds: false,
        };
        let m = minimise_bounded(&mut f, 3.0, 6.0, tight).unwrap();
        assert_eq!(m.evaluations, 7);
        assert_eq!(calls, 7);
        let mut failing = |x: f64| -> Result<f64, String> {
            if x > 4.0 {
                Err(format!("unstable at {x}"))
            } else {
                Ok(x)
            }
        };
        let e = minimise_bounded(&mut failing, 3.0, 6.0, ScalarOptions::default());
        assert!(e.unwrap_err().starts_with("unstable at"));
    }

    #[test]
    fn a_bracket_of_three_points_starts_from_their_parabola() {
        // A smooth, nearly parabolic peak: from the grid's best and its neighbours the
        // search needs fewer runs than from the bare interval.
        let peak = 0.33;
        let g = |x: f64| -(x - peak).powi(2) + 0.3 * (x - peak).powi(3);
        let options = ScalarOptions::default();
        let mut f = ok(g);
        let grid = [(0.2, g(0.2)), (0.3, g(0.3)), (0.5, g(0.5))];
        let warm = maximise_bracketed(&mut f, grid, options).unwrap();
        let cold = maximise_bounded(&mut f, 0.2, 0.5, options).unwrap();
        for m in [&warm, &cold] {
            assert!((m.x - peak).abs() <= 2e-3 * peak, "{m:?}");
        }
        assert!(warm.evaluations < cold.evaluations, "{warm:?} {cold:?}");
        assert_eq!(warm.points.len(), warm.evaluations + 3);
        // A bracket whose middle is not the best is not searched: its best point is it.
        let mut calls = 0;
        let mut counting = |x: f64| -> Result<f64, ()> {
            calls += 1;
            Ok(x)
        };
        let m = maximise_bracketed(&mut counting, [(0.1, 0.1), (0.2, 0.2), (0.3, 0.3)], options)
            .unwrap();
        assert_eq!((m.x, m.evaluations, calls), (0.3, 0, 0));
    }

    #[test]
    fn a_zero_width_interval_is_its_point() {
        let mut f = ok(|x: f64| x * x);
        let m = minimise_bounded(&mut f, 0.3, 0.3, ScalarOptions::default()).unwrap();
        assert_eq!((m.x, m.evaluations), (0.3, 1));
    }
}
