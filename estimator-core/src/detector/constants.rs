//! Every number the detector decides by, with what it means and where it was measured.
//!
//! Where a comment cites `detection.md, "The detector" point N`, that is point N of the
//! numbered list in docs/detection.md, "The influence test" (the method); "What was tried"
//! and `§ "…"` (the section whose title ends so) are the measurements of the alternatives in
//! docs/history/detection-rounds.md, each figure there naming the sweep it came from. The
//! detection level `K` itself is not here: the trainer calibrates it into the blob
//! (`threshold = K²`, `K = 10` by default, `fit --influence-k`; "The detector" point 4, and
//! § "where the reading lies" for the table of `K` against the extrapolation scale), as it
//! does the scale's ceiling (`fit --max-extrapolation`, 4).

// ---- The paper's staged variance search (§4.3) ----

/// The paper's separation: a hypothesis isolates its sensors only if the next best one at its
/// stage scores at least this many times higher. A fault makes every sub-ensemble that reads
/// the faulty sensor inconsistent by orders of magnitude, whereas extrapolation beyond the
/// calibrated workspace raises all of them alike. Also the margin a look-alike's isolation
/// needs (detection.md, "The detector" point 6).
pub const SEPARATION: f32 = 10.0;

/// The margin by which the paper's statistic must confirm an isolation by the influence test:
/// every other sub-ensemble of the context scores at least this many times the isolated
/// sensor's. Where the models merely extrapolate the variances single no sensor out. With 2×,
/// the influence-level false alarms on `default` over 4 × 300 s went from 1,233 to 0 of
/// 374,400 samples at unchanged isolation (detection.md, "What was tried", long clean
/// streams); 10× instead cost 7–10 points of isolation with one sensor excluded (detection.md,
/// § "one sensor left out").
pub const CONFIRMATION: f32 = 2.0;

/// With the influence test running, the paper's rule isolates a sensor only where that
/// sensor's fault explains at least this share of what the best hypothesis explains (the two
/// tests must not contradict each other): it removed the clean episodes the variance search
/// started on `weak-torsion` (961 → 0 of 1,094,400 samples) for 95.6 → 94.3 % of ≥ 2 mm steps
/// isolated within 10 samples (detection.md, "What was tried", the variance search alone).
pub const AGREEMENT: f32 = 0.5;

/// Sensors excluded from which the paper's variances decide alone (the influence test runs
/// with nothing or one sensor excluded). From there a blame stands only when two consecutive
/// samples make it, the first `unreliable`: on one sample the noise can carry a tight
/// threshold (20 calibration poses) over 1 (detection.md, "One step", the search's point 6).
pub const VARIANCES_ALONE_FROM: u8 = 2;

// ---- Failing closed ----

/// Influence-test score from which a detection that cannot be pinned on one sensor makes the
/// estimate unreliable (twice the detection level in amplitude). Between 1 and this, the
/// estimate stays nominal, its pose weighted away from the suspected sensors: where the
/// models extrapolate, their disagreement reaches the detection level on clean data now and
/// then, and a controller should not lose its pose for that. From the detection level itself
/// 1,332 of 374,400 clean samples on `default` were `unreliable`, from twice the level none
/// (detection.md, "What was tried", unreliable from the detection level). The same for the
/// step test's score where no sensor is isolated on that sample: a step that large is a fault
/// (the baseline learns only from clean samples, so it stands while the fault does), and where
/// one sensor does not explain it, several biased at once may read like a motion of the neck
/// (detection.md, § "several faults at once").
pub const UNRELIABLE_SCORE: f32 = 4.0;

/// The same for the disagreement's size alone (the influence test's raw score, in `K²`): a
/// fault too large for the linearised signatures leaves much unexplained, which must not hide
/// it. Set after an 8 mm step on `default` at 10 Hz stayed `nominal` with 8.7° of error for
/// 0.9 s (detection.md, "What was tried", the raw-size rule).
pub const UNRELIABLE_RAW: f32 = 16.0;

/// Parity ratio from which a pose that does not explain the readings is acted on (four
/// times the detection level in amplitude): the fault set is searched, and the estimate
/// fails closed where none is found. Below it the decision stands: a fault too small to
/// tell its sensor from its look-alikes moves the pose little, and the forward model's
/// residual spread, fitted on 20 calibration poses, puts clean ratios of 2–3.5 now and
/// then on the 834 s clean streams of the fault matrix.
pub const UNRELIABLE_PARITY: f32 = 4.0;

// ---- The nominal pose (detection.md, "The detector" point 8) ----

/// How much the influence test's evidence shifts the nominal weights: `π_g ∝
/// exp(−HYPOTHESIS_WEIGHT·(E_best − E_g)/K²)`, so a hypothesis that explains `K²` more than
/// another weighs `e⁴` ≈ 55 times as much.
pub const HYPOTHESIS_WEIGHT: f32 = 4.0;

/// How much the paper's variances shift the nominal weights: a sub-ensemble whose test ratio
/// is 1 above the lowest weighs `e^-VARIANCE_WEIGHT` as much. Measured at 0, 1, 2 and 4 on
/// the 8 design × rate sweeps, clean max against worst trusted error after a step
/// (detection.md, § "the pose while a fault is unproven").
pub const VARIANCE_WEIGHT: f32 = 2.0;

// ---- The influence test (detection.md, "The detector" points 4–6) ----

/// The level test asks the best hypothesis to explain `K²` plus this multiple of what it
/// leaves unexplained: where the models extrapolate beyond the calibrated workspace they
/// disagree in every direction at once, and no single sensor explains that; a fault on one
/// sensor leaves little unexplained. At `K = 10`, 4 × 300 s clean on `default`: weight 1
/// flagged 36,265 of 374,400 samples, weight 3 10,066 (detection.md, "What was tried").
pub const RESIDUAL_WEIGHT: f32 = 3.0;

/// The influence test isolates its best hypothesis only if it explains the models'
/// disagreement better than the runner-up by this share of `K²` (the `K²/4` margin); sensors
/// within it of the best are look-alikes. `K²` left 2 mm steps `unreliable` on look-alike
/// sensors, `K²/4` isolated 99.3 % of ≥ 2 mm steps on `default`, `K²/10` mis-isolated
/// (detection.md, "What was tried", isolation gap).
pub const ISOLATION_GAP: f32 = 0.25;

/// How much more of the normalised influences (in their noise variance: one degree of
/// freedom's worth) a pair of sensors that leaves the level test's best sensor out must
/// explain for that sensor not to be isolated: two drifts on l3 and l5 on `default` read as
/// a fault of healthy l2, whose isolation left the pair to pull the pose 11° off unseen.
/// Over the 24 design × rate × poses pair sweeps, cases beyond the bound 19,156 → 18,936 and
/// cases flagging a healthy sensor 4,331 → 3,396; a margin of 0 measured the same
/// (docs/history/detection-rounds.md, eleventh round).
pub const PAIR_MARGIN: f32 = 1.0;

/// Time constant of the smoothing of the influences before the level test (s): sensor noise
/// averages out, a fault stays. It took ≥ 2 mm steps isolated within 10 samples on
/// `weak-torsion` from 85 to 96.7 % (detection.md, "What was tried", jump test).
pub const TAU_LEVEL_S: f32 = 0.02;
/// Time constant of the baseline a step is measured against (s) (detection.md, "The
/// detector" point 5).
pub const TAU_BASE_S: f32 = 0.5;
/// Time constant of the mean of what the step test explains on clean samples (s): the
/// constant-false-alarm-rate reference that follows noise and speed of motion.
pub const TAU_ENERGY_S: f32 = 1.0;
/// A step must explain this many times that mean (the 50× step; detection.md, "The
/// detector" point 5).
pub const STEP_K2: f32 = 50.0;
/// Floor of that mean (normalised units): changes of the order of the leave-one-out spread
/// are never a step.
pub const STEP_FLOOR: f32 = 1.0;
/// The step test runs only at sample periods up to this (s): between two samples of a slower
/// stream the neck moves as much as a fault would (at 10 Hz a move of 0.5 s is 5 samples; at
/// 10 Hz the test flagged 120 of 360 clean samples: detection.md, "What was tried").
pub const STEP_MAX_PERIOD_S: f32 = 0.02;

// ---- The bounded step (docs/mcu.md, "Bounded step") ----

/// Stages a step searches beyond the first one of its excluded set (that stage, the
/// influence test's context with nothing or one sensor excluded, is searched on every step).
/// A search that finds nothing consistent there continues on the next step at the stage after
/// the last one searched, the estimate `unreliable` meanwhile (nominal where the last search
/// that went as deep blamed no one, nothing excluded): no step evaluates more than
/// its first stage's models and one deeper stage's (with nothing excluded 28 + 70 at most,
/// against 210 for the whole search), and a fault of `k` sensors found at stage `k + 1` of a
/// fresh search is isolated `k − 2` samples later than a search in one step would (up to
/// 2 samples, 4 faults at once). Only the verdict "nothing consistent at stage m" is carried
/// from one step to the next (faults persist; the neck moves): every stage is tested on one
/// sample's readings, and the first stage again on every sample, so that what it decides
/// (a fault gone, or one it can isolate) ends the search at once.
pub const MAX_DEEPER_STAGES: u8 = 1;

/// The most models one step evaluates ([`crate::Estimate::evaluations`]): the 28 of stage 2
/// and the 70 of stage 4, the largest stage. (With one sensor excluded: its 7 stage-2 models,
/// the 21 of stage 3 and the 35 of stage 4 that do not read it, and the 28 of stage 2 again
/// when a re-admission needs the influence test: 91.)
pub const MAX_STEP_EVALUATIONS: u16 = 28 + 70;
