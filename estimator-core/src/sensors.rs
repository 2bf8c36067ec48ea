//! Sets of the 8 length sensors: the vocabulary of the detector (the sensors excluded, at their
//! rails, latched, judged faulty, hypothesised faulty) and of what the host tools print.
//!
//! A set is one byte, bit `i` for sensor `l{i+1}` (index `i`, 0-based), the same bits as the
//! estimate's `faulty` mask and the blob's model masks, so that [`SensorSet::bits`] and
//! `From<u8>` convert for free. Every operation is a `const fn` on that byte: a set costs what
//! the hand-written bit twiddling did.

use core::fmt;

use crate::masks::N_SENSORS;

/// A set of sensors (bit `i` = sensor `l{i+1}`).
///
/// Shown as the sensors' names, ascending and separated by commas (`l1,l4`), and the empty
/// set as `-` (a table cell or a log field is never blank).
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(transparent)]
pub struct SensorSet(u8);

impl SensorSet {
    /// No sensor.
    pub const EMPTY: SensorSet = SensorSet(0);
    /// All 8 sensors.
    pub const ALL: SensorSet = SensorSet(u8::MAX);

    /// The set whose bit `i` is sensor `l{i+1}`.
    #[inline(always)]
    pub const fn from_bits(bits: u8) -> Self {
        SensorSet(bits)
    }

    /// The set as its bit mask (the estimate's `faulty` integer).
    #[inline(always)]
    pub const fn bits(self) -> u8 {
        self.0
    }

    /// The set of the one sensor of index `i` (0-based); empty for an index of no sensor.
    #[inline(always)]
    pub const fn single(i: u8) -> Self {
        match 1u8.checked_shl(i as u32) {
            Some(b) => SensorSet(b),
            None => SensorSet::EMPTY,
        }
    }

    /// Whether sensor `i` (0-based) is in the set.
    #[inline(always)]
    pub const fn contains(self, i: u8) -> bool {
        self.0 & SensorSet::single(i).0 != 0
    }

    /// The set with sensor `i` added.
    #[inline(always)]
    #[must_use]
    pub const fn with(self, i: u8) -> Self {
        SensorSet(self.0 | SensorSet::single(i).0)
    }

    /// Adds sensor `i`.
    #[inline(always)]
    pub fn insert(&mut self, i: u8) {
        *self = self.with(i);
    }

    /// Removes sensor `i`.
    #[inline(always)]
    pub fn remove(&mut self, i: u8) {
        self.0 &= !SensorSet::single(i).0;
    }

    /// Sensors in either set.
    #[inline(always)]
    #[must_use]
    pub const fn union(self, other: SensorSet) -> Self {
        SensorSet(self.0 | other.0)
    }

    /// Sensors in both sets.
    #[inline(always)]
    #[must_use]
    pub const fn intersection(self, other: SensorSet) -> Self {
        SensorSet(self.0 & other.0)
    }

    /// Sensors of `self` not in `other`.
    #[inline(always)]
    #[must_use]
    pub const fn difference(self, other: SensorSet) -> Self {
        SensorSet(self.0 & !other.0)
    }

    /// Whether every sensor of `self` is in `other`.
    #[inline(always)]
    pub const fn is_subset(self, other: SensorSet) -> bool {
        self.0 & other.0 == self.0
    }

    /// Number of sensors in the set (0..=8).
    #[inline(always)]
    pub const fn len(self) -> u8 {
        self.0.count_ones() as u8
    }

    /// Whether the set has no sensor.
    #[inline(always)]
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The lowest sensor's index (`None` for the empty set).
    #[inline(always)]
    pub const fn first(self) -> Option<u8> {
        if self.0 == 0 {
            None
        } else {
            Some(self.0.trailing_zeros() as u8)
        }
    }

    /// The members' indices, ascending.
    #[inline(always)]
    pub const fn iter(self) -> Members {
        Members(self.0)
    }
}

impl From<u8> for SensorSet {
    #[inline(always)]
    fn from(bits: u8) -> Self {
        SensorSet(bits)
    }
}

impl From<SensorSet> for u8 {
    #[inline(always)]
    fn from(s: SensorSet) -> u8 {
        s.0
    }
}

/// The indices (0-based) of a set's sensors, ascending: at most 8 rounds.
#[derive(Clone, Copy, Debug)]
pub struct Members(u8);

impl Iterator for Members {
    type Item = u8;

    #[inline(always)]
    fn next(&mut self) -> Option<u8> {
        if self.0 == 0 {
            return None;
        }
        let i = self.0.trailing_zeros() as u8;
        self.0 &= self.0.wrapping_sub(1);
        Some(i)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.0.count_ones() as usize;
        (n, Some(n))
    }
}

impl ExactSizeIterator for Members {}

impl IntoIterator for SensorSet {
    type Item = u8;
    type IntoIter = Members;

    fn into_iter(self) -> Members {
        self.iter()
    }
}

impl FromIterator<u8> for SensorSet {
    /// The set of the indices given (indices of no sensor are left out).
    fn from_iter<I: IntoIterator<Item = u8>>(iter: I) -> Self {
        iter.into_iter().fold(SensorSet::EMPTY, SensorSet::with)
    }
}

impl fmt::Display for SensorSet {
    /// `l1,l4`; `-` for the empty set.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_empty() {
            return f.write_str("-");
        }
        for (n, i) in self.iter().enumerate() {
            if n > 0 {
                f.write_str(",")?;
            }
            write!(f, "l{}", u32::from(i) + 1)?;
        }
        Ok(())
    }
}

impl fmt::Debug for SensorSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{{{self}}}")
    }
}

#[cfg(feature = "defmt")]
impl defmt::Format for SensorSet {
    fn format(&self, f: defmt::Formatter<'_>) {
        defmt::write!(f, "{=u8:#010b}", self.0);
    }
}

// One byte holds a set: the estimate's mask and the blob's model masks are bytes too.
const _: () = assert!(N_SENSORS == 8, "a SensorSet is one byte: 8 sensors");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_is_its_bits() {
        let s = SensorSet::from(0b1001);
        assert_eq!(s.bits(), 0b1001);
        assert_eq!(u8::from(s), 0b1001);
        assert!(s.contains(0) && s.contains(3) && !s.contains(1));
        assert!(!s.contains(8), "no sensor 8");
        assert_eq!(s.len(), 2);
        assert_eq!(s.first(), Some(0));
        assert_eq!(SensorSet::EMPTY.first(), None);
        assert_eq!(SensorSet::single(9), SensorSet::EMPTY);
    }

    #[test]
    fn set_operations() {
        let a = SensorSet::from(0b0110);
        let b = SensorSet::from(0b0011);
        assert_eq!(a.union(b).bits(), 0b0111);
        assert_eq!(a.intersection(b).bits(), 0b0010);
        assert_eq!(a.difference(b).bits(), 0b0100);
        assert!(SensorSet::from(0b0100).is_subset(a) && !b.is_subset(a));
        let mut c = SensorSet::EMPTY;
        c.insert(7);
        c.insert(2);
        assert_eq!(c.bits(), 0b1000_0100);
        c.remove(7);
        c.remove(5);
        assert_eq!(c.bits(), 0b0100);
        assert!(SensorSet::EMPTY.is_empty() && !c.is_empty());
    }

    #[test]
    fn members_ascend_and_collect_back() {
        let s = SensorSet::from(0b1010_0101);
        let m: Vec<u8> = s.iter().collect();
        assert_eq!(m, [0, 2, 5, 7]);
        assert_eq!(s.iter().len(), 4);
        assert_eq!(m.into_iter().collect::<SensorSet>(), s);
        assert_eq!(SensorSet::ALL.iter().count(), N_SENSORS);
    }

    #[test]
    fn shown_by_name() {
        assert_eq!(format!("{}", SensorSet::from(0b1001)), "l1,l4");
        assert_eq!(format!("{}", SensorSet::single(7)), "l8");
        assert_eq!(format!("{}", SensorSet::EMPTY), "-");
        assert_eq!(format!("{:?}", SensorSet::from(0b10)), "{l2}");
    }
}
