//! Bounded minimisation of an objective of a few parameters, each in a closed interval:
//! a coarse start grid, then a projected compass (pattern) search, and the profile of
//! one parameter (the others re-optimised at each of its values) with the interval where
//! the profile stays within χ²_min + 1.
//!
//! Generic over the objective (`FnMut(&[f64]) -> Result<f64, E>`), so it is tested on
//! known functions; the calibration passes the χ² of the tank observations.

use serde::Serialize;

/// How far a search goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchOptions {
    /// Values per parameter of the start grid (1: the start point only).
    pub grid_points: usize,
    /// First step of the pattern search, as a fraction of each parameter's width.
    pub initial_step: f64,
    /// The search stops when every step is below this fraction of its width.
    pub final_step: f64,
    /// At most this many evaluations in the pattern search.
    pub max_evaluations: usize,
}

/// A minimum found by [`minimise`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Minimum {
    /// The point.
    pub x: Vec<f64>,
    /// The objective there.
    pub value: f64,
    /// Evaluations spent (grid and search).
    pub evaluations: usize,
    /// Per parameter, whether the point lies on a bound (within the final step).
    pub at_bound: Vec<bool>,
}

/// `x` clamped into `bounds`.
fn project(x: &mut [f64], bounds: &[[f64; 2]]) {
    for (v, [lo, hi]) in x.iter_mut().zip(bounds) {
        *v = v.clamp(*lo, *hi);
    }
}

/// The points of a grid of `n` values per free parameter (a parameter of zero width
/// keeps its value of `base`), in lexicographic order.
fn grid(bounds: &[[f64; 2]], base: &[f64], n: usize) -> Vec<Vec<f64>> {
    let mut points = vec![base.to_vec()];
    for (i, [lo, hi]) in bounds.iter().enumerate() {
        if hi <= lo || n < 2 {
            continue;
        }
        let values: Vec<f64> = (0..n)
            .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
            .collect();
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |&v| {
                    let mut q = p.clone();
                    q[i] = v;
                    q
                })
            })
            .collect();
    }
    points
}

/// Minimises `f` over the box `bounds` from `start` (clamped): the best point of a
/// start grid, then a compass search that tries ± one step along each parameter
/// (projected onto the box), moves to the first improvement, and halves every step
/// when none improves. Parameters of zero width stay fixed.
pub fn minimise<E>(
    f: &mut dyn FnMut(&[f64]) -> Result<f64, E>,
    bounds: &[[f64; 2]],
    start: &[f64],
    options: SearchOptions,
) -> Result<Minimum, E> {
    let mut evaluations = 0usize;
    let eval = |x: &[f64], f: &mut dyn FnMut(&[f64]) -> Result<f64, E>, n: &mut usize| {
        *n += 1;
        f(x)
    };
    let mut x = start.to_vec();
    project(&mut x, bounds);
    let mut best = eval(&x, f, &mut evaluations)?;
    if options.grid_points >= 2 {
        for p in grid(bounds, &x.clone(), options.grid_points) {
            let v = eval(&p, f, &mut evaluations)?;
            if v < best {
                best = v;
                x = p;
            }
        }
    }
    let width: Vec<f64> = bounds.iter().map(|[lo, hi]| (hi - lo).max(0.0)).collect();
    let mut step: Vec<f64> = width.iter().map(|w| w * options.initial_step).collect();
    let limit = evaluations + options.max_evaluations;
    'search: while step
        .iter()
        .zip(&width)
        .any(|(s, w)| *w > 0.0 && *s > w * options.final_step)
    {
        let mut improved = false;
        for i in 0..x.len() {
            if width[i] <= 0.0 {
                continue;
            }
            for sign in [1.0, -1.0] {
                if evaluations >= limit {
                    break 'search;
                }
                let mut trial = x.clone();
                trial[i] += sign * step[i];
                project(&mut trial, bounds);
                if trial[i] == x[i] {
                    continue;
                }
                let v = eval(&trial, f, &mut evaluations)?;
                if v < best {
                    best = v;
                    x = trial;
                    improved = true;
                    break;
                }
            }
        }
        if !improved {
            step.iter_mut().for_each(|s| *s *= 0.5);
        }
    }
    let at_bound = x
        .iter()
        .zip(bounds)
        .zip(&width)
        .map(|((v, [lo, hi]), w)| {
            *w > 0.0
                && ((v - lo).abs() <= w * options.final_step
                    || (hi - v).abs() <= w * options.final_step)
        })
        .collect();
    Ok(Minimum {
        x,
        value: best,
        evaluations,
        at_bound,
    })
}

/// One point of a profile.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProfilePoint {
    /// The profiled parameter's value.
    pub value: f64,
    /// The objective with the other parameters re-optimised.
    pub chi_square: f64,
    /// The other parameters' values there (the profiled one included, in order).
    pub x: Vec<f64>,
}

/// The profile of parameter `index`: `n` values across its bounds, at each the other
/// parameters re-optimised from `best` (the global minimum) with `options`.
pub fn profile<E>(
    f: &mut dyn FnMut(&[f64]) -> Result<f64, E>,
    bounds: &[[f64; 2]],
    best: &[f64],
    index: usize,
    n: usize,
    options: SearchOptions,
) -> Result<Vec<ProfilePoint>, E> {
    let [lo, hi] = bounds[index];
    let n = n.max(2);
    let mut points = Vec::with_capacity(n);
    for k in 0..n {
        let v = lo + (hi - lo) * k as f64 / (n - 1) as f64;
        let mut b = bounds.to_vec();
        b[index] = [v, v];
        let mut start = best.to_vec();
        start[index] = v;
        let m = minimise(f, &b, &start, options)?;
        points.push(ProfilePoint {
            value: v,
            chi_square: m.value,
            x: m.x,
        });
    }
    Ok(points)
}

/// The interval of a profile: the values where χ² ≤ `chi_square_min` + 1, the edges
/// found by linear interpolation between profile points and clipped to the profile's
/// ends; with whether each edge is a bound (the profile does not rise past χ²_min + 1
/// there). `None` when no point is within.
pub fn interval(points: &[ProfilePoint], chi_square_min: f64) -> Option<([f64; 2], [bool; 2])> {
    let level = chi_square_min + 1.0;
    let inside: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].chi_square <= level)
        .collect();
    let (&first, &last) = (inside.first()?, inside.last()?);
    let cross = |a: &ProfilePoint, b: &ProfilePoint| {
        let t = (level - a.chi_square) / (b.chi_square - a.chi_square);
        a.value + t.clamp(0.0, 1.0) * (b.value - a.value)
    };
    let lo = if first == 0 {
        points[0].value
    } else {
        cross(&points[first], &points[first - 1])
    };
    let hi = if last + 1 == points.len() {
        points[last].value
    } else {
        cross(&points[last], &points[last + 1])
    };
    Some(([lo, hi], [first == 0, last + 1 == points.len()]))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    const OPTIONS: SearchOptions = SearchOptions {
        grid_points: 3,
        initial_step: 0.25,
        final_step: 1e-6,
        max_evaluations: 5000,
    };

    #[test]
    fn finds_an_interior_minimum() {
        let mut f = |x: &[f64]| -> Result<f64, ()> {
            Ok((x[0] - 0.3).powi(2) + 4.0 * (x[1] + 1.2).powi(2) + 1.0)
        };
        let m = minimise(&mut f, &[[0.0, 1.0], [-2.0, 2.0]], &[0.9, 1.5], OPTIONS).unwrap();
        assert!((m.x[0] - 0.3).abs() < 1e-5, "{:?}", m.x);
        assert!((m.x[1] + 1.2).abs() < 1e-5, "{:?}", m.x);
        assert!((m.value - 1.0).abs() < 1e-9);
        assert_eq!(m.at_bound, [false, false]);
    }

    #[test]
    fn stops_at_a_bound_and_says_so() {
        // Unconstrained minimum at x0 = −1, outside [0, 1]; x1 free at 0.5.
        let mut f =
            |x: &[f64]| -> Result<f64, ()> { Ok((x[0] + 1.0).powi(2) + (x[1] - 0.5).powi(2)) };
        let m = minimise(&mut f, &[[0.0, 1.0], [0.0, 1.0]], &[0.7, 0.7], OPTIONS).unwrap();
        assert_eq!(m.x[0], 0.0);
        assert!((m.x[1] - 0.5).abs() < 1e-5);
        assert_eq!(m.at_bound, [true, false]);
        for v in &m.x {
            assert!((0.0..=1.0).contains(v));
        }
    }

    #[test]
    fn profile_interval_of_a_quadratic_is_one_sigma() {
        // χ² = ((a − 1)/0.5)² + ((b − a)/0.1)²: b follows a, so the profile in a is
        // ((a − 1)/0.5)² and its interval 1 ± 0.5.
        let mut f = |x: &[f64]| -> Result<f64, ()> {
            Ok(((x[0] - 1.0) / 0.5).powi(2) + ((x[1] - x[0]) / 0.1).powi(2))
        };
        let bounds = [[-1.0, 3.0], [-5.0, 5.0]];
        let best = minimise(&mut f, &bounds, &[0.0, 0.0], OPTIONS).unwrap();
        let p = profile(&mut f, &bounds, &best.x, 0, 41, OPTIONS).unwrap();
        let (iv, at_bound) = interval(&p, best.value).unwrap();
        // Linear interpolation of a parabola on a 0.1 grid: within 0.01 of ±σ.
        assert!((iv[0] - 0.5).abs() < 0.01, "{iv:?}");
        assert!((iv[1] - 1.5).abs() < 0.01, "{iv:?}");
        assert_eq!(at_bound, [false, false]);
        // A profile still within at an end is clipped there.
        let (iv, at_bound) = interval(&p[..21], best.value).unwrap();
        assert_eq!(iv[1], p[20].value);
        assert_eq!(at_bound, [false, true]);
    }
}
