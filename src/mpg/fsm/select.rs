//! The selection rule of a step, as the paper states it: keep the `K`
//! candidates with the highest R_phy among those the simulator accepted,
//! choose the one of them with the highest R_phy + beta R_sem, and ask for
//! another attempt when the choice's R_sem is below epsilon. One addition:
//! a candidate whose body fell is kept only when every one fell (and then
//! the machine asks for another attempt too).
//!
//! R_sem is only computed for the kept `K` (it is the costly score), so the
//! machine asks `top_k` which to score, then `select` over the scored
//! candidates; `select` applies `top_k` itself, so the rule is in one place.

use crate::mpg::types::Candidate;

/// The knobs of the rule for one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rule {
    /// Candidates kept by R_phy (K).
    pub top_k: usize,
    pub beta: f32,
    /// R_sem below this asks for another attempt; `None` never does (the
    /// open-loop ablation).
    pub epsilon: Option<f32>,
}

/// What the rule made of a step's candidates.
#[derive(Debug, Clone, PartialEq)]
pub enum Selection {
    /// Every rollout was rejected: nothing can be chosen.
    NoneEligible,
    Chosen {
        index: usize,
        /// R_phy + beta R_sem of the choice.
        r_total: f32,
        /// The choice's R_sem is below epsilon.
        below_epsilon: bool,
    },
}

/// Indices of the at most `k` candidates the simulator accepted, highest
/// R_phy first (ties keep the proposal order). A candidate with the same
/// tokens as one already kept is the same motion with the same R_phy, so it
/// does not take a slot: the slots go to motions that differ. Where any
/// candidate's body stayed up, the ones that fell are left out: R_phy
/// discounts later tokens, so a rollout falling at its last token could
/// otherwise outrank one that stands, and a fall is what the person
/// watching can least use.
pub fn top_k(candidates: &[Candidate], k: usize) -> Vec<usize> {
    let accepted = |i: &usize| candidates[*i].rejected.is_none();
    let any_upright = (0..candidates.len()).any(|i| accepted(&i) && !candidates[i].fell);
    let mut eligible: Vec<usize> = (0..candidates.len())
        .filter(|i| accepted(i) && !(any_upright && candidates[*i].fell))
        .collect();
    eligible.sort_by(|&a, &b| candidates[b].r_phy.total_cmp(&candidates[a].r_phy));
    let k = k.max(1);
    let mut kept: Vec<usize> = Vec::with_capacity(k.min(eligible.len()));
    for i in eligible {
        if kept.len() == k {
            break;
        }
        if !kept
            .iter()
            .any(|&j| candidates[j].tokens == candidates[i].tokens)
        {
            kept.push(i);
        }
    }
    kept
}

/// The rule over candidates whose R_phy is set and whose R_sem is set for
/// at least the `top_k` of them (ties keep the earlier candidate).
pub fn select(rule: &Rule, candidates: &[Candidate]) -> Selection {
    let total = |c: &Candidate| c.r_phy + rule.beta * c.r_sem;
    let mut chosen: Option<(usize, f32)> = None;
    for i in top_k(candidates, rule.top_k) {
        let t = total(&candidates[i]);
        if chosen.is_none_or(|(_, best)| t > best) {
            chosen = Some((i, t));
        }
    }
    match chosen {
        None => Selection::NoneEligible,
        Some((index, r_total)) => Selection::Chosen {
            index,
            r_total,
            below_epsilon: rule.epsilon.is_some_and(|e| candidates[index].r_sem < e),
        },
    }
}

/// R_phy as the rule reads it: in [0, 1], or `None` (rejected) when the
/// simulator returned no finite value.
pub fn clamp_r_phy(r_phy: f32) -> Option<f32> {
    r_phy.is_finite().then(|| r_phy.clamp(0.0, 1.0))
}

/// R_sem as the rule reads it: in [-1, 1], a non-finite score counting as
/// the worst.
pub fn clamp_r_sem(r_sem: f32) -> f32 {
    if r_sem.is_finite() {
        r_sem.clamp(-1.0, 1.0)
    } else {
        -1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tokens::Token;

    /// A candidate proposing `tokens`, from (R_phy, R_sem), `None` R_phy
    /// meaning rejected.
    fn cand(tokens: Vec<Token>, r_phy: Option<f32>, r_sem: f32) -> Candidate {
        Candidate {
            tokens,
            r_phy: r_phy.unwrap_or(0.0),
            r_sem,
            r_total: 0.0,
            in_top_k: false,
            fell: false,
            rejected: r_phy.is_none().then(|| "rejected".into()),
        }
    }

    const RULE: Rule = Rule {
        top_k: 2,
        beta: 1.0,
        epsilon: Some(0.4),
    };

    #[test]
    fn the_rule_on_a_table_of_steps() {
        struct Row {
            why: &'static str,
            rule: Rule,
            cands: Vec<(Option<f32>, f32)>,
            top: Vec<usize>,
            want: Option<(usize, bool)>,
        }
        let rows = vec![
            Row {
                why: "best R_sem outside the top K is not chosen",
                rule: RULE,
                cands: vec![(Some(0.1), 1.0), (Some(0.9), 0.5), (Some(0.8), 0.7)],
                top: vec![1, 2],
                want: Some((2, false)),
            },
            Row {
                why: "beta weighs R_sem against R_phy",
                rule: Rule { beta: 0.1, ..RULE },
                cands: vec![(Some(0.1), 1.0), (Some(0.9), 0.5), (Some(0.8), 0.7)],
                top: vec![1, 2],
                want: Some((1, false)),
            },
            Row {
                why: "rejected rollouts are never kept, even with the best R_phy",
                rule: RULE,
                cands: vec![(None, 1.0), (Some(0.2), 0.5), (Some(0.3), 0.5)],
                top: vec![2, 1],
                want: Some((2, false)),
            },
            Row {
                why: "a choice below epsilon asks for another attempt",
                rule: RULE,
                cands: vec![(Some(0.5), 0.3), (Some(0.6), 0.1)],
                top: vec![1, 0],
                want: Some((0, true)),
            },
            Row {
                why: "R_sem equal to epsilon is enough",
                rule: RULE,
                cands: vec![(Some(0.5), 0.4)],
                top: vec![0],
                want: Some((0, false)),
            },
            Row {
                why: "open loop never asks again",
                rule: Rule {
                    epsilon: None,
                    ..RULE
                },
                cands: vec![(Some(0.5), -1.0)],
                top: vec![0],
                want: Some((0, false)),
            },
            Row {
                why: "ties keep the proposal order",
                rule: RULE,
                cands: vec![(Some(0.5), 0.5), (Some(0.5), 0.5), (Some(0.5), 0.5)],
                top: vec![0, 1],
                want: Some((0, false)),
            },
            Row {
                why: "K of 0 still keeps one",
                rule: Rule { top_k: 0, ..RULE },
                cands: vec![(Some(0.2), 0.9), (Some(0.3), 0.5)],
                top: vec![1],
                want: Some((1, false)),
            },
            Row {
                why: "all rejected leaves nothing to choose",
                rule: RULE,
                cands: vec![(None, 0.9), (None, 0.9)],
                top: vec![],
                want: None,
            },
        ];
        for row in rows {
            let cands: Vec<Candidate> = (0..)
                .zip(&row.cands)
                .map(|(i, &(p, s))| cand(vec![i], p, s))
                .collect();
            assert_eq!(top_k(&cands, row.rule.top_k), row.top, "{}", row.why);
            let got = match select(&row.rule, &cands) {
                Selection::NoneEligible => None,
                Selection::Chosen {
                    index,
                    r_total,
                    below_epsilon,
                } => {
                    let c = &cands[index];
                    assert!((r_total - (c.r_phy + row.rule.beta * c.r_sem)).abs() < 1e-6);
                    Some((index, below_epsilon))
                }
            };
            assert_eq!(got, row.want, "{}", row.why);
        }
    }

    #[test]
    fn a_repeated_proposal_does_not_take_a_second_slot() {
        // The generator proposed [7, 7] three times; the rising [7, 9] has a
        // lower R_phy but is the only other motion, so it is kept and scored.
        let cands = vec![
            cand(vec![7, 7], Some(0.9), 0.1),
            cand(vec![7, 7], Some(0.9), 0.1),
            cand(vec![7, 9], Some(0.8), 0.6),
            cand(vec![7, 7], Some(0.9), 0.1),
        ];
        assert_eq!(top_k(&cands, 2), vec![0, 2]);
        assert!(matches!(
            select(&RULE, &cands),
            Selection::Chosen { index: 2, .. }
        ));
    }

    #[test]
    fn a_candidate_that_fell_is_kept_only_when_every_one_fell() {
        let fell = |tokens, r_phy, r_sem| Candidate {
            fell: true,
            ..cand(tokens, Some(r_phy), r_sem)
        };
        // The best R_phy and R_sem fell at its last token: the upright ones are kept.
        let cands = vec![
            fell(vec![1], 0.9, 0.9),
            cand(vec![2], Some(0.6), 0.5),
            cand(vec![3], Some(0.5), 0.5),
        ];
        assert_eq!(top_k(&cands, 2), vec![1, 2]);
        assert!(matches!(
            select(&RULE, &cands),
            Selection::Chosen { index: 1, .. }
        ));
        // Fewer upright than K: the slot stays empty rather than take a fall.
        assert_eq!(top_k(&cands[..2], 2), vec![1]);
        // Every one fell: the rule still chooses, by R_phy and R_sem.
        let all_fell = vec![fell(vec![1], 0.4, 0.5), fell(vec![2], 0.6, 0.5)];
        assert_eq!(top_k(&all_fell, 2), vec![1, 0]);
    }

    #[test]
    fn scores_are_clamped_and_non_finite_ones_rejected_or_worst() {
        assert_eq!(clamp_r_phy(1.5), Some(1.0));
        assert_eq!(clamp_r_phy(-0.5), Some(0.0));
        assert_eq!(clamp_r_phy(f32::NAN), None);
        assert_eq!(clamp_r_sem(2.0), 1.0);
        assert_eq!(clamp_r_sem(f32::INFINITY), -1.0);
        assert_eq!(clamp_r_sem(0.25), 0.25);
    }
}
