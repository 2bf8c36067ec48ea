//! Progress of the long library runs (`sweep`, `report`): a [`WorkCounter`] shared by the
//! worker threads, told to an optional callback; the binaries feed it to an `indicatif` bar on
//! a terminal ([`bar`], [`bar_callback`]); library callers that want none pass `None`.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar on stderr when it is a terminal and not `quiet`; hidden otherwise. With a
/// length it counts units of work, without one it spins and counts rows.
pub fn bar(len: Option<u64>, quiet: bool, what: &str) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let (bar, template) = match len {
        Some(n) => (
            ProgressBar::new(n),
            "{msg} [{bar:40}] {pos}/{len} {elapsed}",
        ),
        None => (
            ProgressBar::new_spinner(),
            "{spinner} {msg}: {pos} rows {elapsed}",
        ),
    };
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    bar.set_message(what.to_string());
    bar
}

/// A progress bar fed by a library run's `(done, total)` reports.
pub fn bar_callback(bar: &ProgressBar) -> impl Fn(u64, u64) + Sync + '_ {
    move |done, total| {
        bar.set_length(total);
        bar.set_position(done);
    }
}

/// Told `(done, total)` units of work after each unit, from any worker thread.
pub type OnProgress<'a> = &'a (dyn Fn(u64, u64) + Sync);

/// A count of work done, shared by worker threads, reported to an optional callback.
pub struct WorkCounter<'a> {
    done: AtomicU64,
    total: u64,
    report: Option<OnProgress<'a>>,
}

impl std::fmt::Debug for WorkCounter<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WorkCounter")
            .field("done", &self.done())
            .field("total", &self.total)
            .finish_non_exhaustive()
    }
}

impl<'a> WorkCounter<'a> {
    /// `total` units of work to do; `report` (if any) is told `(0, total)` at once.
    pub fn new(total: u64, report: Option<OnProgress<'a>>) -> Self {
        if let Some(r) = report {
            r(0, total);
        }
        WorkCounter {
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
        let p = WorkCounter::new(10, Some(&cb));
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
        let quiet = WorkCounter::new(2, None);
        quiet.add(1);
        assert_eq!((quiet.done(), quiet.total()), (1, 2));
    }
}
