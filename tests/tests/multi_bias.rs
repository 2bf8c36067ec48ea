//! Several biases at once ([`firmware_sim::multi`], docs/detection.md, "Several faults at once").
//!
//! GIVEN a blob fitted on 20 static poses of each design (seed 1) and its 300 Hz trajectory,
//! WHEN every pair and every triple of sensors is biased by 4 mm at once (signs alternating),
//! THEN the samples a controller would trust from 0.5 s to 1 s after the onset are beyond the
//! late-error bound (twice the larger of the clean stream's worst and that of the clean stream
//! with the set's sensors left out) in no more cases than the detector lets through today.
//!
//! Several biases at once are a known limit with 20 calibration poses (the README says so);
//! these ceilings guard against a change that trusts more of them (a pair isolation tried once
//! turned three 4 mm biases on `default`, never trusted, into a `degraded` pose 12° off). Each
//! ceiling is today's count plus 2, but `default`'s, which are 0.

use firmware_sim::multi::{MultiBias, Outcome};
use firmware_sim::replay::config_at;
use neck_sim::design::Design;

/// (design, ceiling of the 28 pairs, ceiling of the 56 triples) beyond the bound late.
const CEILINGS: [(Design, usize, usize); 5] = [
    (Design::Default, 0, 0),
    (Design::Variant, 4, 8),
    (Design::IncrementalAdc, 5, 14),
    (Design::WeakTorsion, 11, 26),
    (Design::Hysteresis, 10, 29),
];

#[test]
fn four_mm_biases_on_several_sensors_are_trusted_no_more_often_than_today() {
    let mut report = String::new();
    let mut failures = Vec::new();
    for (design, pairs, triples) in CEILINGS {
        let bench = MultiBias::new(
            design,
            300.0,
            1,
            20,
            config_at(300.0).expect("a valid rate"),
        );
        let clean = bench.clean().expect("the clean stream runs");
        assert!(
            clean.unreliable == 0 && clean.isolated == 0,
            "{design}: the clean stream is flagged: {clean:?}"
        );
        for (k, ceiling) in [(2, pairs), (3, triples)] {
            let cases = bench.cases(k, 4.0).expect("the biased streams run");
            let mut over: Vec<&Outcome> = Vec::new();
            for c in &cases {
                let left_out = bench.left_out(c.sensors).expect("the stream runs");
                if Outcome::beyond_bound(c.late, &clean, left_out) {
                    over.push(c);
                }
            }
            report.push_str(&format!(
                "{design}, {k} sensors at 4 mm: {} of {} trusted beyond the bound late\n",
                over.len(),
                cases.len()
            ));
            if over.len() > ceiling {
                failures.push(format!(
                    "{design}, {k} sensors: {} > {ceiling}: {:?}",
                    over.len(),
                    over.iter().map(|c| (c.sensors, c.late)).collect::<Vec<_>>()
                ));
            }
        }
    }
    println!("{report}");
    assert!(failures.is_empty(), "{failures:#?}\n{report}");
}
