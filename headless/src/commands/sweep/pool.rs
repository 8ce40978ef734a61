//! Work spread over threads: `jobs` scoped threads take items in order from a shared
//! counter, each item computed on one thread (a run is single-threaded and
//! deterministic), and the results come back to the calling thread as they finish, then
//! are returned in the items' order. So what is computed never depends on `jobs`; only
//! the wall time does.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;

/// `f(i)` for every `i` in `0..n` on `jobs` threads; `done(i, &result)` is called on the
/// calling thread as each finishes (for progress). Before starting an item a thread asks
/// `stop()`: once it says true, no further item is started and the unstarted ones are
/// `None`.
pub fn map<R: Send>(
    jobs: usize,
    n: usize,
    f: &(dyn Fn(usize) -> R + Sync),
    stop: &(dyn Fn() -> bool + Sync),
    done: &mut dyn FnMut(usize, &R),
) -> Vec<Option<R>> {
    let mut out: Vec<Option<R>> = (0..n).map(|_| None).collect();
    if n == 0 {
        return out;
    }
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<(usize, R)>();
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, n) {
            let tx = tx.clone();
            let next = &next;
            scope.spawn(move || loop {
                if stop() {
                    break;
                }
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= n {
                    break;
                }
                if tx.send((i, f(i))).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        for (i, r) in rx {
            done(i, &r);
            out[i] = Some(r);
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_order_whatever_the_threads() {
        let f = |i: usize| (0..=i as u64).map(|k| k * k).sum::<u64>();
        let serial = map(1, 50, &f, &|| false, &mut |_, _| {});
        for jobs in [2, 3, 8, 200] {
            let mut seen = 0;
            let par = map(jobs, 50, &f, &|| false, &mut |_, _| seen += 1);
            assert_eq!(par, serial);
            assert_eq!(seen, 50);
        }
        assert_eq!(serial[49], Some((0..50u64).map(|k| k * k).sum()));
    }

    #[test]
    fn a_stop_leaves_the_rest_unstarted() {
        let started = AtomicUsize::new(0);
        let f = |i: usize| {
            started.fetch_add(1, Ordering::Relaxed);
            i
        };
        let stop = || started.load(Ordering::Relaxed) >= 5;
        let out = map(1, 20, &f, &stop, &mut |_, _| {});
        assert_eq!(out.iter().filter(|r| r.is_some()).count(), 5);
        assert!(out[..5].iter().all(Option::is_some));
        assert!(map(2, 0, &f, &|| false, &mut |_, _| {}).is_empty());
    }
}
