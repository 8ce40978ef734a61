//! The optimum load of a sweep with a `pto.load_coefficient` axis: for each combination
//! of the model and the other keys, the grid's best R_u by mean generated power, then a
//! bounded search ([`crate::search`]) between the best point's neighbours on the grid
//! for the refined best.

use std::collections::HashMap;

use serde::Serialize;

use super::file::{Sweep, Value};
use crate::model::ModelKind;
use crate::search::{maximise_bounded, maximise_bracketed, ScalarOptions};

/// The axis whose optimum is sought.
pub const LOAD_KEY: &str = "pto.load_coefficient";

/// Relative precision of the refined optimum load.
pub const RELATIVE_TOLERANCE: f64 = 1e-3;

/// One grid point of a group.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridPoint {
    /// R_u.
    pub load: f64,
    /// Mean generated power there (`None`: the run failed or has no figure).
    pub power: Option<f64>,
    /// The run.
    pub run: usize,
}

/// The runs of one combination of the model and the keys other than the load.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// The model.
    pub model: ModelKind,
    /// The values of [`other_keys`], in that order.
    pub values: Vec<Value>,
    /// Its grid points, by increasing load.
    pub points: Vec<GridPoint>,
}

/// The optimum of one group.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Optimum {
    /// The grid's best load.
    pub grid_best_load_coefficient: f64,
    /// Its power.
    pub grid_best_power_w: f64,
    /// The refined best load (the grid's when the search found nothing better).
    pub best_load_coefficient: f64,
    /// Its power.
    pub best_power_w: f64,
    /// Runs the refinement took.
    pub evaluations: usize,
}

/// The columns of a sweep other than the load, in results.csv's order and naming (a
/// replicate key marked, [`Sweep::columns`]): each replicate has its own optimum.
pub fn other_keys(sweep: &Sweep) -> Vec<String> {
    sweep
        .columns()
        .into_iter()
        .filter(|k| k != LOAD_KEY)
        .collect()
}

/// The groups of a sweep, in the order of their first run; `None` when the sweep has no
/// load axis. `power(run)` gives a run's mean generated power.
pub fn groups(sweep: &Sweep, power: &dyn Fn(usize) -> Option<f64>) -> Option<Vec<Group>> {
    let load_at = sweep.axes.iter().position(|a| a.key == LOAD_KEY)?;
    let mut index: HashMap<(ModelKind, Vec<usize>), usize> = HashMap::new();
    let mut groups: Vec<Group> = Vec::new();
    for run in sweep.runs() {
        let load = run.values[load_at].as_f64()?;
        let mut digits = run.digits.clone();
        digits.remove(load_at);
        let mut values = run.values.clone();
        values.remove(load_at);
        let g = *index.entry((run.model, digits)).or_insert_with(|| {
            groups.push(Group {
                model: run.model,
                values,
                points: Vec::new(),
            });
            groups.len() - 1
        });
        groups[g].points.push(GridPoint {
            load,
            power: power(run.index),
            run: run.index,
        });
    }
    for g in &mut groups {
        g.points.sort_by(|a, b| a.load.total_cmp(&b.load));
    }
    Some(groups)
}

impl Group {
    /// The points that have a power.
    fn valid(&self) -> Vec<GridPoint> {
        self.points
            .iter()
            .filter(|p| p.power.is_some_and(f64::is_finite))
            .copied()
            .collect()
    }

    /// The grid's best point (the lowest load of equal powers) and the bracket of its
    /// neighbours on the grid (the point itself at an end of the axis).
    pub fn bracket(&self) -> Option<(GridPoint, [f64; 2])> {
        let (p, [lo, hi]) = self.bracket_points()?;
        Some((p, [lo.load, hi.load]))
    }

    /// The grid's best point and its neighbours (the point itself at an end).
    fn bracket_points(&self) -> Option<(GridPoint, [GridPoint; 2])> {
        let pts = self.valid();
        let mut best = 0;
        for (i, p) in pts.iter().enumerate() {
            if p.power > pts[best].power {
                best = i;
            }
        }
        let p = *pts.get(best)?;
        let lo = if best > 0 { pts[best - 1] } else { p };
        let hi = pts.get(best + 1).copied().unwrap_or(p);
        Some((p, [lo, hi]))
    }

    /// The grid's best and the refined best: `power_at(load)` runs the group's scenario at
    /// another load, searched within the bracket to [`RELATIVE_TOLERANCE`]. `None` when no
    /// point of the group has a power.
    pub fn refine<E>(
        &self,
        power_at: &mut dyn FnMut(f64) -> Result<f64, E>,
    ) -> Result<Option<Optimum>, E> {
        let Some((p, [lo, hi])) = self.bracket_points() else {
            return Ok(None);
        };
        let power = |q: GridPoint| q.power.unwrap_or(f64::NAN);
        let grid_power = power(p);
        let mut best = (p.load, grid_power);
        let mut evaluations = 0;
        if hi.load > lo.load {
            let options = ScalarOptions {
                relative_tolerance: RELATIVE_TOLERANCE,
                absolute_tolerance: 1e-9 * (hi.load - lo.load),
                max_evaluations: 60,
                evaluate_bounds: false,
            };
            // An interior best starts from the parabola through it and its neighbours;
            // a best at an end of the axis searches the interval to its neighbour.
            let m = if lo.load < p.load && p.load < hi.load {
                let bracket = [
                    (lo.load, power(lo)),
                    (p.load, grid_power),
                    (hi.load, power(hi)),
                ];
                maximise_bracketed(power_at, bracket, options)?
            } else {
                maximise_bounded(power_at, lo.load, hi.load, options)?
            };
            evaluations = m.evaluations;
            if m.value > best.1 {
                best = (m.x, m.value);
            }
        }
        Ok(Some(Optimum {
            grid_best_load_coefficient: p.load,
            grid_best_power_w: grid_power,
            best_load_coefficient: best.0,
            best_power_w: best.1,
            evaluations,
        }))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use std::path::Path;

    use super::*;

    fn sweep(axes: &str) -> Sweep {
        Sweep::parse(
            &format!("format = 1\nscenario = \"x.toml\"\nmodels = [\"lumped\", \"multibody\"]\n[axes]\n{axes}"),
            Path::new("s.toml"),
        )
        .unwrap()
    }

    /// A power curve with its peak at R_u = 0.23 + 0.1 × the mass's position.
    fn curve(s: &Sweep, run: usize) -> Option<f64> {
        let r = s.run(run);
        let keys = s.keys();
        let at = |k: &str| keys.iter().position(|x| *x == k).unwrap();
        let peak = 0.23 + 0.1 * r.digits[at("buoy.mass_kg")] as f64;
        let load = r.values[at(LOAD_KEY)].as_f64().unwrap();
        Some(10.0 - 40.0 * (load - peak).powi(2))
    }

    #[test]
    fn groups_take_the_other_keys_in_order() {
        // The load axis first and listed out of order: groups still sort it.
        let s = sweep(
            "\"pto.load_coefficient\" = [0.3, 0.1, 0.2, 0.4]\n\"buoy.mass_kg\" = [78, 178]\n",
        );
        assert_eq!(other_keys(&s), ["buoy.mass_kg"]);
        let g = groups(&s, &|i| curve(&s, i)).unwrap();
        assert_eq!(g.len(), 4);
        assert_eq!(g[0].model, ModelKind::Lumped);
        assert_eq!(g[1].values, [Value::Integer(178)]);
        assert_eq!(g[2].model, ModelKind::Multibody);
        let loads: Vec<f64> = g[0].points.iter().map(|p| p.load).collect();
        assert_eq!(loads, [0.1, 0.2, 0.3, 0.4]);
        assert_eq!(g[0].points[0].run, 2);
        assert!(groups(&sweep("\"buoy.mass_kg\" = [78]\n"), &|_| Some(1.0)).is_none());
    }

    #[test]
    fn refines_between_the_neighbours_of_the_grid_best() {
        let s = sweep(
            "\"buoy.mass_kg\" = [78, 178]\n\"pto.load_coefficient\" = [0.1, 0.2, 0.3, 0.4, 0.5]\n",
        );
        let g = groups(&s, &|i| curve(&s, i)).unwrap();
        for (k, group) in g.iter().enumerate() {
            let peak = 0.23 + 0.1 * (k % 2) as f64;
            let mut f = |x: f64| -> Result<f64, ()> { Ok(10.0 - 40.0 * (x - peak).powi(2)) };
            let o = group.refine(&mut f).unwrap().unwrap();
            assert_eq!(
                o.grid_best_load_coefficient,
                if k % 2 == 0 { 0.2 } else { 0.3 }
            );
            assert!(
                (o.best_load_coefficient - peak).abs() <= 2.0 * RELATIVE_TOLERANCE * peak,
                "{o:?}"
            );
            assert!(o.best_power_w >= o.grid_best_power_w);
            assert!(o.evaluations > 0 && o.evaluations < 20, "{o:?}");
        }
    }

    #[test]
    fn an_optimum_beyond_the_grid_stays_at_its_end() {
        let s = sweep("\"pto.load_coefficient\" = [0.1, 0.2, 0.3]\n");
        // Power rises with the load: the best is the last point, bracket [0.2, 0.3].
        let g = groups(&s, &|i| s.run(i).values[0].as_f64()).unwrap();
        let (p, bracket) = g[0].bracket().unwrap();
        assert_eq!((p.load, bracket), (0.3, [0.2, 0.3]));
        let mut f = |x: f64| -> Result<f64, ()> { Ok(x) };
        let o = g[0].refine(&mut f).unwrap().unwrap();
        assert!(
            o.best_load_coefficient <= 0.3 && o.best_load_coefficient > 0.299,
            "{o:?}"
        );
        assert_eq!(o.best_power_w, o.best_load_coefficient);
    }

    #[test]
    fn failed_runs_are_left_out_and_a_lone_point_is_not_searched() {
        let s = sweep("\"pto.load_coefficient\" = [0.1, 0.2, 0.3]\n");
        let g = groups(&s, &|i| (i % 3 == 1).then_some(4.0)).unwrap();
        let mut calls = 0;
        let mut f = |_x: f64| -> Result<f64, ()> {
            calls += 1;
            Ok(0.0)
        };
        let o = g[0].refine(&mut f).unwrap().unwrap();
        assert_eq!((o.best_load_coefficient, o.evaluations), (0.2, 0));
        let none = groups(&s, &|_| None).unwrap();
        assert!(none[0].refine(&mut f).unwrap().is_none());
        assert_eq!(calls, 0);
    }
}
