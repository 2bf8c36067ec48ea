//! The influence test's state over time, per context (our extension of §4.3: the test runs
//! with nothing or one sensor excluded).

use crate::blob::ModelSet;
use crate::influence::{Signatures, Tracker};
use crate::sensors::SensorSet;

/// One tracker with nothing excluded, and one for the sensor currently excluded alone (set up
/// from that sensor's table when it changes).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Trackers {
    all: Tracker,
    one: Tracker,
    /// The sensor `one` is set up for ([`NO_SENSOR`]: none yet).
    one_sensor: u8,
}

/// No sensor.
const NO_SENSOR: u8 = u8::MAX;

impl Trackers {
    /// The trackers of `set`'s influence test, for samples `period_s` apart.
    pub(crate) fn new(set: &ModelSet<'_>, period_s: f32) -> Self {
        let all = Tracker::new(set.header().influence.signatures(), period_s);
        Trackers {
            all,
            one: all,
            one_sensor: NO_SENSOR,
        }
    }

    /// The signatures of the test with nothing excluded (the re-admission check).
    pub(crate) fn signatures(&self) -> &Signatures {
        self.all.signatures()
    }

    /// The tracker of the test with `forced` excluded: nothing or one sensor (`None` for
    /// more, and for a sensor without a table, which a validated blob never lacks). The other
    /// forgets its smoothed influences: they were not computed at this sample.
    pub(super) fn context(
        &mut self,
        set: &ModelSet<'_>,
        forced: SensorSet,
    ) -> Option<&mut Tracker> {
        if !forced.is_empty() {
            self.all.forget();
        }
        let e = match (forced.first(), forced.len()) {
            (None, _) => {
                self.one.forget();
                return Some(&mut self.all);
            }
            (Some(e), 1) => e,
            _ => {
                self.one.forget();
                return None;
            }
        };
        if self.one_sensor != e {
            let rows = set.exclusion(usize::from(e))?;
            let threshold = set.header().influence.threshold;
            self.one.restart(rows, threshold);
            self.one_sensor = e;
        }
        Some(&mut self.one)
    }
}
