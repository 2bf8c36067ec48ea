//! Progress of the long library runs (`sweep`, `report`), for a display the binary owns (an
//! `indicatif` bar on a terminal); library callers that want none pass `None`.

use std::sync::atomic::{AtomicU64, Ordering};

/// Told `(done, total)` units of work after each unit, from any worker thread.
pub type OnProgress<'a> = &'a (dyn Fn(u64, u64) + Sync);

/// A count of work done, shared by worker threads, reported to an optional callback.
pub struct Progress<'a> {
    done: AtomicU64,
    total: u64,
    report: Option<OnProgress<'a>>,
}

impl std::fmt::Debug for Progress<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Progress")
            .field("done", &self.done())
            .field("total", &self.total)
            .finish_non_exhaustive()
    }
}

impl<'a> Progress<'a> {
    /// `total` units of work to do; `report` (if any) is told `(0, total)` at once.
    pub fn new(total: u64, report: Option<OnProgress<'a>>) -> Self {
        if let Some(r) = report {
            r(0, total);
        }
        Progress {
            done: AtomicU64::new(0),
            total,
            report,
        }
    }

    /// `n` more units done (never counted beyond the total).
    pub fn add(&self, n: u64) {
        let done = (self.done.fetch_add(n, Ordering::Relaxed) + n).min(self.total);
        if let Some(r) = self.report {
            r(done, self.total);
        }
    }

    /// Units done so far.
    pub fn done(&self) -> u64 {
        self.done.load(Ordering::Relaxed).min(self.total)
    }

    /// Units in all.
    pub fn total(&self) -> u64 {
        self.total
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn reports_every_unit_from_threads_and_stops_at_the_total() {
        let seen = Mutex::new(Vec::new());
        let cb = |d: u64, t: u64| seen.lock().unwrap().push((d, t));
        let p = Progress::new(10, Some(&cb));
        std::thread::scope(|s| {
            for _ in 0..3 {
                s.spawn(|| {
                    for _ in 0..4 {
                        p.add(1);
                    }
                });
            }
        });
        assert_eq!(p.done(), 10);
        let seen = seen.into_inner().unwrap();
        assert_eq!(seen.len(), 13);
        assert_eq!(seen[0], (0, 10));
        assert!(seen.iter().all(|&(d, t)| t == 10 && d <= 10));
        assert_eq!(seen.iter().map(|s| s.0).max(), Some(10));
        // Without a callback it only counts.
        let quiet = Progress::new(2, None);
        quiet.add(1);
        assert_eq!((quiet.done(), quiet.total()), (1, 2));
    }
}
