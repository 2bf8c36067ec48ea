//! The mask tables against the paper's counts, and the stage lookups.

use super::*;

#[test]
fn counts_match_the_paper() {
    for (s, m) in (FIRST_STAGE..=LAST_STAGE).enumerate() {
        let n = MASKS.iter().filter(|x| x.count_ones() == m as u32).count();
        assert_eq!(n, STAGE_LEN[s]);
        assert!(MASKS[STAGE_START[s]..STAGE_START[s] + STAGE_LEN[s]]
            .iter()
            .all(|x| x.count_ones() == m as u32));
    }
    assert_eq!(STAGE_LEN.iter().sum::<usize>(), N_MODELS);
}

#[test]
fn masks_are_unique_and_indexed() {
    for (i, &m) in MASKS.iter().enumerate() {
        assert_eq!(model_of_mask(m), Some(i));
        assert_eq!(stage_of_model(i) as u32, m.count_ones());
        let used: u8 = USED[i][..8 - m.count_ones() as usize]
            .iter()
            .fold(0, |a, &s| a | (1 << s));
        assert_eq!(used, !m);
    }
    assert_eq!(model_of_mask(0b1), None);
    assert_eq!(model_of_mask(0xff), None);
}

#[test]
fn sub_ensembles_have_nine_minus_m_models_that_avoid_h() {
    for h in 0u16..256 {
        let h = h as u8;
        let k = h.count_ones();
        if !(1..=4).contains(&k) {
            continue;
        }
        let m: Vec<usize> = members(h).collect();
        assert_eq!(m.len(), 8 - k as usize, "h = {h:08b}");
        assert!(m.iter().all(|&i| MASKS[i] & h == h));
    }
}

#[test]
fn stage_lookups_are_total() {
    for m in [0u8, 1, 6, 7, 8, u8::MAX] {
        assert_eq!(Stage::new(m), None, "m = {m}");
    }
    for (i, &s) in Stage::ALL.iter().enumerate() {
        assert_eq!(usize::from(s.get()), i + 2);
        assert_eq!(Stage::new(s.get()), Some(s));
        assert_eq!(s.of(&STAGE_START), STAGE_START[i]);
        assert_eq!(s.of(&STAGE_LEN), STAGE_LEN[i]);
    }
    // Hypotheses of 1..=4 sensors have a stage; the empty set and 5 or more sensors do not.
    assert_eq!(Stage::of_hypothesis(0), None);
    assert_eq!(Stage::of_hypothesis(0b1), Some(Stage::S2));
    assert_eq!(Stage::of_hypothesis(0b1111), Some(Stage::S5));
    assert_eq!(Stage::of_hypothesis(0b1_1111), None);
    assert_eq!(Stage::of_hypothesis(0xff), None);
    for (i, &m) in MASKS.iter().enumerate() {
        assert_eq!(u32::from(Stage::of_model(i).get()), m.count_ones());
    }
    assert_eq!(Stage::of_model(N_MODELS), Stage::S5);
    assert_eq!(Stage::of_model(usize::MAX), Stage::S5);
}
