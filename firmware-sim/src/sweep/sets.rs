//! The fault sets of the multi-fault sweep: what each case injects, on which
//! sensors, and the families they are judged by.

use estimator_core::SensorSet;
use neck_sim::design::Design;
use neck_sim::faults::{FaultMode, GroupMode};

/// Which cases `firmware-sim sweep --faults` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Faults {
    /// One fault at a time: the single-fault sweep ([`super::run_simulated`]).
    Singles,
    /// Two sensors at once: pairs of steps, pairs of drifts, a bias beside a hard fault.
    Pairs,
    /// Three sensors at once: triples of steps.
    Triples,
    /// A converter's fault on every sensor it reads ([`Design::converter_groups`]).
    Groups,
}

impl Faults {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Faults::Singles => "singles",
            Faults::Pairs => "pairs",
            Faults::Triples => "triples",
            Faults::Groups => "groups",
        }
    }
}

/// What kind of fault set a case is, for the summary's rows and goals.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    /// Step biases on two sensors.
    StepPair,
    /// Drifts on two sensors.
    DriftPair,
    /// A bias on one sensor and a hard fault (zero, freeze, NaN) on another.
    BiasHard,
    /// Step biases on three sensors.
    StepTriple,
    /// A common-mode offset on a converter group.
    GroupOffset,
    /// A common gain error on a converter group.
    GroupGain,
}

impl Family {
    /// Every family, in the summary's order.
    pub const ALL: [Family; 6] = [
        Family::StepPair,
        Family::DriftPair,
        Family::BiasHard,
        Family::StepTriple,
        Family::GroupOffset,
        Family::GroupGain,
    ];

    /// Name in tables and in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Family::StepPair => "step pair",
            Family::DriftPair => "drift pair",
            Family::BiasHard => "bias + hard fault",
            Family::StepTriple => "step triple",
            Family::GroupOffset => "group offset",
            Family::GroupGain => "group gain",
        }
    }

    /// Whether it is a converter group's fault.
    pub fn is_group(self) -> bool {
        matches!(self, Family::GroupOffset | Family::GroupGain)
    }
}

/// One fault set: a fault per sensor of `sensors`, all from the same onset.
#[derive(Clone, Debug, PartialEq)]
pub struct SetFault {
    /// Its family.
    pub family: Family,
    /// The faulty sensors.
    pub sensors: SensorSet,
    /// The fault of each sensor of the set (0-based sensor, what it does), in sensor order.
    pub modes: Vec<(usize, FaultMode)>,
    /// Magnitude for the rows: mm (steps, offsets, the bias beside a hard fault), mm/s
    /// (drifts), percent (gains).
    pub size: f64,
    /// The row's detail: `same` or `opposite`/`mixed` signs, the hard fault's name, the
    /// converter group's name.
    pub detail: String,
}

impl SetFault {
    /// Row label: family, size and detail (both global signs in one row).
    pub fn label(&self) -> String {
        let unit = match self.family {
            Family::DriftPair => "mm/s",
            Family::GroupGain => "%",
            _ => "mm",
        };
        let gap = if unit == "%" { "" } else { " " };
        format!(
            "{} {}{gap}{unit}, {}",
            self.family.name(),
            self.size,
            self.detail
        )
    }

    /// Each sensor's fault as `l1 bias +2`, joined by `; ` (the CSV's `faults`).
    pub fn describe(&self) -> String {
        let one = |(s, m): &(usize, FaultMode)| {
            let what = match *m {
                FaultMode::Bias(b) => format!("bias {b:+}"),
                FaultMode::Drift(r) => format!("drift {r:+}"),
                FaultMode::Gain(g) => format!("gain {:+}", 100.0 * g),
                other => other.name().to_string(),
            };
            format!("l{} {what}", s + 1)
        };
        self.modes.iter().map(one).collect::<Vec<_>>().join("; ")
    }

    /// Whether a fault of the set only shows slowly (a drift, a freeze): its window is
    /// [`super::SLOW_WINDOW_S`], else [`super::STEP_WINDOW_S`].
    pub fn slow(&self) -> bool {
        self.modes
            .iter()
            .any(|(_, m)| matches!(m, FaultMode::Drift(_) | FaultMode::Freeze))
    }
}

/// The sizes each family is swept at.
#[derive(Clone, Debug, PartialEq)]
pub struct SetSizes {
    /// Step sizes of pairs and triples (mm), each with every sign pattern.
    pub steps: Vec<f64>,
    /// Drift rates of pairs (mm/s), same and opposite signs.
    pub drifts: Vec<f64>,
    /// The bias beside a hard fault (mm), both signs.
    pub bias_beside_hard: f64,
    /// Common-mode offsets of a group (mm), both signs.
    pub offsets: Vec<f64>,
    /// Common gain errors of a group (fractions), both signs.
    pub gains: Vec<f64>,
}

impl Default for SetSizes {
    /// Steps of 0.5–8 mm, drifts of 1 mm/s, a 2 mm bias beside a hard fault, group offsets
    /// of 0.5–4 mm and group gain errors of 1–5 %.
    fn default() -> Self {
        SetSizes {
            steps: vec![0.5, 1.0, 2.0, 4.0, 8.0],
            drifts: vec![1.0],
            bias_beside_hard: 2.0,
            offsets: vec![0.5, 1.0, 2.0, 4.0],
            gains: vec![0.01, 0.02, 0.05],
        }
    }
}

/// Every set of `k` of `sensors` (ascending), in lexicographic order.
pub fn subsets(sensors: &[usize], k: usize) -> Vec<Vec<usize>> {
    if k == 0 {
        return vec![Vec::new()];
    }
    let mut out = Vec::new();
    for (i, &s) in sensors.iter().enumerate() {
        for mut rest in subsets(&sensors[i + 1..], k - 1) {
            rest.insert(0, s);
            out.push(rest);
        }
    }
    out
}

/// Every pattern of signs over `k` sensors (bit `i` set: sensor `i` negative), with `same`
/// whether all agree.
fn sign_patterns(k: usize) -> impl Iterator<Item = (Vec<f64>, bool)> {
    (0..1u32 << k).map(move |bits| {
        let signs: Vec<f64> = (0..k)
            .map(|i| if bits & (1 << i) != 0 { -1.0 } else { 1.0 })
            .collect();
        let same = bits == 0 || bits == (1 << k) - 1;
        (signs, same)
    })
}

/// Steps of every size and sign pattern on every set of `k` of `sensors`.
fn step_sets(sensors: &[usize], k: usize, steps: &[f64], family: Family) -> Vec<SetFault> {
    let mixed = if k == 2 { "opposite" } else { "mixed" };
    let mut out = Vec::new();
    for set in subsets(sensors, k) {
        for &size in steps {
            for (signs, same) in sign_patterns(k) {
                out.push(SetFault {
                    family,
                    sensors: set.iter().map(|&s| s as u8).collect(),
                    modes: set
                        .iter()
                        .zip(&signs)
                        .map(|(&s, sign)| (s, FaultMode::Bias(sign * size)))
                        .collect(),
                    size,
                    detail: (if same { "same signs" } else { mixed }).to_string(),
                });
            }
        }
    }
    out
}

/// The cases of `--faults pairs`: steps and drifts on every pair, and a bias beside a hard
/// fault on every ordered pair (bias on the first, hard fault on the second).
pub fn pair_sets(sensors: &[usize], sizes: &SetSizes) -> Vec<SetFault> {
    let mut out = step_sets(sensors, 2, &sizes.steps, Family::StepPair);
    for set in subsets(sensors, 2) {
        for &rate in &sizes.drifts {
            for (signs, same) in sign_patterns(2) {
                out.push(SetFault {
                    family: Family::DriftPair,
                    sensors: set.iter().map(|&s| s as u8).collect(),
                    modes: vec![
                        (set[0], FaultMode::Drift(signs[0] * rate)),
                        (set[1], FaultMode::Drift(signs[1] * rate)),
                    ],
                    size: rate,
                    detail: (if same { "same signs" } else { "opposite" }).to_string(),
                });
            }
        }
    }
    let b = sizes.bias_beside_hard;
    for &biased in sensors {
        for &hard in sensors.iter().filter(|&&h| h != biased) {
            for mode in [FaultMode::Zero, FaultMode::Freeze, FaultMode::Nan] {
                for sign in [1.0, -1.0] {
                    let mut modes = vec![(biased, FaultMode::Bias(sign * b)), (hard, mode)];
                    modes.sort_by_key(|(s, _)| *s);
                    out.push(SetFault {
                        family: Family::BiasHard,
                        sensors: [biased as u8, hard as u8].into_iter().collect(),
                        modes,
                        size: b,
                        detail: mode.name().to_string(),
                    });
                }
            }
        }
    }
    out
}

/// The cases of `--faults triples`: steps of every size and sign pattern on every triple.
pub fn triple_sets(sensors: &[usize], sizes: &SetSizes) -> Vec<SetFault> {
    step_sets(sensors, 3, &sizes.steps, Family::StepTriple)
}

/// The cases of `--faults groups`: on each converter group of `design` (its sensors among
/// `sensors`), a common offset and a common gain error of each size and both signs.
pub fn group_sets(design: Design, sensors: &[usize], sizes: &SetSizes) -> Vec<SetFault> {
    let mut out = Vec::new();
    for g in design.converter_groups() {
        let members: Vec<usize> = g.sensors().filter(|s| sensors.contains(s)).collect();
        if members.is_empty() {
            continue;
        }
        let modes = |m: GroupMode| members.iter().map(|&s| (s, m.per_sensor())).collect();
        let set: SensorSet = members.iter().map(|&s| s as u8).collect();
        let kinds = sizes
            .offsets
            .iter()
            .map(|&o| {
                (
                    Family::GroupOffset,
                    o,
                    GroupMode::Offset as fn(f64) -> GroupMode,
                )
            })
            .chain(
                sizes
                    .gains
                    .iter()
                    .map(|&g| (Family::GroupGain, g, GroupMode::Gain as _)),
            );
        for (family, size, mode) in kinds {
            for sign in [1.0, -1.0] {
                let shown = if family == Family::GroupGain {
                    100.0 * size
                } else {
                    size
                };
                out.push(SetFault {
                    family,
                    sensors: set,
                    modes: modes(mode(sign * size)),
                    size: shown,
                    detail: g.name.to_string(),
                });
            }
        }
    }
    out
}

/// The cases of `faults` on `design` over `sensors` (none for [`Faults::Singles`]).
pub fn sets_of(
    faults: Faults,
    design: Design,
    sensors: &[usize],
    sizes: &SetSizes,
) -> Vec<SetFault> {
    match faults {
        Faults::Singles => Vec::new(),
        Faults::Pairs => pair_sets(sensors, sizes),
        Faults::Triples => triple_sets(sensors, sizes),
        Faults::Groups => group_sets(design, sensors, sizes),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sets_cover_every_choice_of_sensors_once_per_size_and_sign() {
        let all: Vec<usize> = (0..8).collect();
        let sizes = SetSizes::default();
        let pairs = pair_sets(&all, &sizes);
        let steps = pairs
            .iter()
            .filter(|c| c.family == Family::StepPair)
            .count();
        assert_eq!(steps, 28 * 5 * 4);
        let drifts = pairs
            .iter()
            .filter(|c| c.family == Family::DriftPair)
            .count();
        assert_eq!(drifts, 28 * 4);
        let hard = pairs
            .iter()
            .filter(|c| c.family == Family::BiasHard)
            .count();
        assert_eq!(hard, 56 * 3 * 2);
        assert!(pairs
            .iter()
            .all(|c| c.sensors.len() == 2 && c.modes.len() == 2));
        assert_eq!(triple_sets(&all, &sizes).len(), 56 * 5 * 8);
        let groups = group_sets(Design::SensorBoard, &all, &sizes);
        assert_eq!(groups.len(), 2 * 2 * (4 + 3));
        assert_eq!(groups[0].sensors.to_string(), "l1,l2,l3,l4");
        assert_eq!(
            groups[0].describe(),
            "l1 bias +0.5; l2 bias +0.5; l3 bias +0.5; l4 bias +0.5"
        );
        let gain = groups
            .iter()
            .find(|c| c.family == Family::GroupGain)
            .expect("a gain");
        assert_eq!(gain.label(), "group gain 1%, adc-tendons");
    }
}
