//! How the default epsilon was chosen: on the library's own phrasings.
//!
//! Every labelled library clip is cut into windows of `horizon` tokens (what
//! one step appends) and each window is scored against every phrasing of its
//! own action ("matched") and against the first phrasing of the next action in
//! the action set ("mismatched"). The rule: epsilon is the 5th percentile of
//! the matched scores rounded down to 0.05, so a step is re-triggered when its
//! choice scores lower than 95 % of real motion of the asked action does
//! against its own words. `DEFAULT_EPSILON` is 0.05, what the rule gave for
//! the motion-encoder scorer on the 54-action library (matched 5th percentile
//! 0.056, mismatched median 0.112). On the 72-action library with the 96-unit
//! encoder the matched 5th percentile is 0.004 and the mismatched median
//! 0.058, so the rule would give 0.00; 0.05 still keeps 93 % of true matches
//! and re-triggers 49 % of mismatches. A four-token window is too short for
//! the scorer to reject most near-neighbour actions, and a higher epsilon
//! would re-trigger true matches (`icmpg bench mpg` prints these figures for
//! the current parts).

use super::parts::Parts;
use crate::library::ActionSet;

/// R_sem of library windows against matching and mismatching phrasings.
#[derive(Debug, Clone, Default)]
pub struct Calibration {
    pub matched: Vec<f32>,
    pub mismatched: Vec<f32>,
}

impl Calibration {
    /// Scores every window of `horizon` tokens of the parts' demonstrations.
    pub fn measure(parts: &Parts, actions: &ActionSet, horizon: usize) -> Calibration {
        let names: Vec<&str> = actions.iter().map(|a| a.name.as_str()).collect();
        let mut out = Calibration::default();
        for demo in &parts.demonstrations.s_dem {
            let Some(action) = demo.action.as_deref().and_then(|a| actions.get(a)) else {
                continue;
            };
            let next = names
                .iter()
                .position(|n| *n == action.name)
                .map(|i| names[(i + 1) % names.len()])
                .and_then(|n| actions.get(n));
            for window in demo.tokens.chunks(horizon.max(1)) {
                let motion = parts.decode(window);
                for phrasing in &action.phrasings {
                    out.matched
                        .push(parts.scorer.score(phrasing, window, &motion));
                }
                if let Some(other) = next.filter(|o| o.name != action.name)
                    && let Some(phrasing) = other.phrasings.first()
                {
                    out.mismatched
                        .push(parts.scorer.score(phrasing, window, &motion));
                }
            }
        }
        out.matched.sort_by(f32::total_cmp);
        out.mismatched.sort_by(f32::total_cmp);
        out
    }

    /// Share of `scores` at or above `epsilon`.
    pub fn share_at_or_above(scores: &[f32], epsilon: f32) -> f32 {
        if scores.is_empty() {
            return 0.0;
        }
        scores.iter().filter(|&&s| s >= epsilon).count() as f32 / scores.len() as f32
    }

    /// The `p` quantile (0..=1) of sorted `scores` (0 for none).
    pub fn quantile(scores: &[f32], p: f32) -> f32 {
        if scores.is_empty() {
            return 0.0;
        }
        scores[((scores.len() - 1) as f32 * p.clamp(0.0, 1.0)).round() as usize]
    }

    /// The rule in the module docs.
    pub fn epsilon(&self) -> f32 {
        (Calibration::quantile(&self.matched, 0.05) / 0.05).floor() * 0.05
    }
}
