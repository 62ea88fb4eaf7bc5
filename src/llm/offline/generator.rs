//! The offline generator: candidates that play the segment's action's own
//! demonstrations from where the segment stands, and candidates sampled from
//! the demonstrations' token statistics (a bigram model over A_dem and S_dem
//! conditioned on the segment's action, with the same temperature and top-p
//! knobs as a model); the loop's rewards choose among them.
use crate::llm::{Demonstration, GenerateRequest, Generator, LlmError, Proposals, Segment};
use crate::rng::Rng;
use crate::tokens::{FRAMES_PER_TOKEN, Token};
use async_trait::async_trait;
use std::collections::BTreeMap;

/// How much more a sequence of the segment's own action counts than any other.
const OWN_ACTION_WEIGHT: f32 = 4.0;
const OTHER_WEIGHT: f32 = 0.25;
/// The largest share of the next-token distribution given to what followed
/// the last token in the demonstrations; the rest goes to the action's token
/// frequencies, so candidates still differ enough to choose among.
const BIGRAM_SHARE: f32 = 0.45;
/// The share of candidates that play a demonstration of the action from
/// where the segment stands; the rest are sampled token by token.
const ALIGNED_SHARE: f64 = 0.7;
/// Draws per wanted candidate before duplicates are accepted.
const DRAWS_PER_CANDIDATE: usize = 4;

#[derive(Debug, Clone, Copy, Default)]
pub struct OfflineGenerator;

/// Token statistics for one request.
#[derive(Debug, Default)]
struct NGram {
    unigram: BTreeMap<Token, f32>,
    bigram: BTreeMap<Token, BTreeMap<Token, f32>>,
    /// The part of each context's follow weight that comes from the
    /// segment's own action.
    own_follow: BTreeMap<Token, f32>,
    /// Where the action's own sequences start, for a segment with no context.
    starts: BTreeMap<Token, f32>,
}

impl NGram {
    /// The demonstrations' statistics, the segment's own action's
    /// sequences counting more than the others'.
    fn from_request(req: &GenerateRequest, segment: &Segment) -> NGram {
        let mut model = NGram::default();
        for (tokens, own) in sequences(req, segment) {
            let weight = if own { OWN_ACTION_WEIGHT } else { OTHER_WEIGHT };
            model.add(tokens, weight, req.vocabulary);
        }
        model
    }

    fn add(&mut self, tokens: &[Token], weight: f32, vocabulary: usize) {
        let valid: Vec<Token> = tokens
            .iter()
            .copied()
            .filter(|t| (*t as usize) < vocabulary)
            .collect();
        if let Some(first) = valid.first() {
            *self.starts.entry(*first).or_insert(0.0) += weight;
        }
        for t in &valid {
            *self.unigram.entry(*t).or_insert(0.0) += weight;
        }
        for pair in valid.windows(2) {
            *self
                .bigram
                .entry(pair[0])
                .or_default()
                .entry(pair[1])
                .or_insert(0.0) += weight;
            if weight == OWN_ACTION_WEIGHT {
                *self.own_follow.entry(pair[0]).or_insert(0.0) += weight;
            }
        }
    }

    /// The next-token distribution after `last` (or at a segment's start):
    /// what followed `last` in the demonstrations, mixed with the action's
    /// token frequencies. Both are normalised first, so the context keeps its
    /// share however many tokens the action has (a motion goes on from where
    /// it is more often than it jumps to any pose of the action), and that
    /// share is scaled by how much of it the
    /// segment's own action saw: a context met only in other actions'
    /// sequences must not outweigh the segment's action. A segment's first
    /// token comes from where the action's sequences start, not from what
    /// followed the previous segment's pose, so a stand-up starts rising
    /// instead of carrying on sitting.
    fn next(&self, last: Option<Token>, at_start: bool) -> Vec<(Token, f32)> {
        let base = if at_start && !self.starts.is_empty() {
            &self.starts
        } else {
            &self.unigram
        };
        let follow = last
            .filter(|_| !at_start)
            .and_then(|t| Some((self.bigram.get(&t)?, t)));
        let follow_share = follow.map_or(0.0, |(f, t)| {
            let total: f32 = f.values().sum();
            let own = self.own_follow.get(&t).copied().unwrap_or(0.0);
            if total > 0.0 {
                BIGRAM_SHARE * own / total
            } else {
                0.0
            }
        });
        let mut mixed: BTreeMap<Token, f32> = BTreeMap::new();
        let mut add = |dist: &BTreeMap<Token, f32>, share: f32| {
            let total: f32 = dist.values().sum();
            if total > 0.0 && share > 0.0 {
                for (t, w) in dist {
                    *mixed.entry(*t).or_insert(0.0) += share * w / total;
                }
            }
        };
        add(base, 1.0 - follow_share);
        if let Some((f, _)) = follow {
            add(f, follow_share);
        }
        mixed.into_iter().collect()
    }
}

/// The demonstration sequences a segment draws on, each with whether it is
/// of the segment's own action. A one-sided segment draws on its action's
/// demonstrations of the side asked only: the other side's are left out, and
/// so is the action's A_dem (of no known side) when S_dem holds the side
/// asked.
fn sequences<'a>(req: &'a GenerateRequest, segment: &Segment) -> Vec<(&'a [Token], bool)> {
    let action = segment.action.as_str();
    let side = segment.detail.side;
    let other_side = |demo: &Demonstration| {
        demo.action.as_deref() == Some(action)
            && side.is_some()
            && demo.side.is_some_and(|s| Some(s) != side)
    };
    let side_shown = side.is_some()
        && req
            .s_dem
            .iter()
            .any(|d| d.action.as_deref() == Some(action) && d.side == side);
    let a_dem = req
        .a_dem
        .iter()
        .filter(|(name, _)| !(side_shown && name == action))
        .map(|(name, tokens)| (tokens.as_slice(), name == action));
    let s_dem = req
        .s_dem
        .iter()
        .filter(|d| !other_side(d))
        .map(|d| (d.tokens.as_slice(), d.action.as_deref() == Some(action)));
    a_dem.chain(s_dem).collect()
}

/// A candidate that plays one of the action's own demonstrations from where
/// the segment stands: at the same share of its length as the segment has
/// done of its own (so a squat goes down and comes up again within its
/// segment), or, for a segment longer than the demonstration (a count, a
/// long walk), from the tokens done so far, round and round. `None` without
/// a demonstration of the action.
fn aligned(
    own: &[&[Token]],
    req: &GenerateRequest,
    segment: &Segment,
    rng: &mut Rng,
) -> Option<Vec<Token>> {
    if own.is_empty() {
        return None;
    }
    let demo = own[(rng.next_f64() * own.len() as f64) as usize % own.len()];
    let total = (segment.frames / FRAMES_PER_TOKEN).max(1);
    let done = req.segment_tokens.len();
    let at = |k: usize| -> Token {
        let n = done + k;
        let i = if total <= demo.len() {
            (n * demo.len() / total).min(demo.len() - 1)
        } else {
            n % demo.len()
        };
        demo[i]
    };
    Some((0..req.horizon.max(1)).map(at).collect())
}

/// Draws one token: probabilities sharpened or flattened by temperature, then
/// cut to the smallest set whose mass reaches top-p.
fn sample(dist: &[(Token, f32)], temperature: f32, top_p: f32, rng: &mut Rng) -> Option<Token> {
    if dist.is_empty() {
        return None;
    }
    if temperature <= 1e-3 {
        return dist
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
            .map(|(t, _)| *t);
    }
    let mut weighted: Vec<(Token, f64)> = dist
        .iter()
        .map(|(t, p)| (*t, (*p as f64).powf(1.0 / temperature as f64)))
        .collect();
    weighted.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let total: f64 = weighted.iter().map(|(_, w)| w).sum();
    let keep_mass = top_p.clamp(1e-3, 1.0) as f64 * total;
    let mut kept = 0.0;
    let mut cut = weighted.len();
    for (i, (_, w)) in weighted.iter().enumerate() {
        kept += w;
        if kept >= keep_mass {
            cut = i + 1;
            break;
        }
    }
    weighted.truncate(cut);
    let mass: f64 = weighted.iter().map(|(_, w)| w).sum();
    let mut draw = rng.next_f64() * mass;
    for (t, w) in &weighted {
        if draw < *w {
            return Some(*t);
        }
        draw -= w;
    }
    weighted.last().map(|(t, _)| *t)
}

impl OfflineGenerator {
    /// Candidates for one step, sampled without any model.
    pub fn propose_now(&self, req: &GenerateRequest) -> Result<Proposals, LlmError> {
        let segment = req.current().ok_or(LlmError::NoSegment {
            index: req.segment,
            len: req.plan.segments.len(),
        })?;
        let model = NGram::from_request(req, segment);
        if model.unigram.is_empty() {
            return Err(LlmError::Reply {
                reason: format!(
                    "no demonstration tokens to sample from for \"{}\" (the codebook has {} tokens)",
                    segment.action, req.vocabulary
                ),
                excerpt: String::new(),
            });
        }
        let own: Vec<&[Token]> = sequences(req, segment)
            .into_iter()
            .filter(|(tokens, own)| {
                *own && !tokens.is_empty() && tokens.iter().all(|t| (*t as usize) < req.vocabulary)
            })
            .map(|(tokens, _)| tokens)
            .collect();
        let context = req.segment_tokens.last().or(req.prefix.last()).copied();
        let horizon = req.horizon.max(1);
        let wanted = req.candidates.max(1);
        let mut candidates: Vec<Vec<Token>> = Vec::with_capacity(wanted);
        let mut duplicates = Vec::new();
        for draw in 0..wanted * DRAWS_PER_CANDIDATE {
            if candidates.len() == wanted {
                break;
            }
            let mut rng = Rng::fork(req.seed, draw as u64);
            if rng.next_f64() < ALIGNED_SHARE
                && let Some(tokens) = aligned(&own, req, segment, &mut rng)
            {
                if candidates.contains(&tokens) {
                    duplicates.push(tokens);
                } else {
                    candidates.push(tokens);
                }
                continue;
            }
            let mut last = context;
            let mut tokens = Vec::with_capacity(horizon);
            for j in 0..horizon {
                let at_start = j == 0 && req.segment_tokens.is_empty();
                let Some(t) = sample(
                    &model.next(last, at_start),
                    req.temperature,
                    req.top_p,
                    &mut rng,
                ) else {
                    break;
                };
                tokens.push(t);
                last = Some(t);
            }
            if candidates.contains(&tokens) {
                duplicates.push(tokens);
            } else {
                candidates.push(tokens);
            }
        }
        let short = wanted - candidates.len();
        candidates.extend(duplicates.into_iter().take(short));
        Ok(Proposals {
            candidates,
            dropped_tokens: 0,
            warnings: Vec::new(),
        })
    }
}

#[async_trait]
impl Generator for OfflineGenerator {
    fn name(&self) -> String {
        "offline".to_string()
    }

    async fn propose(&self, req: &GenerateRequest) -> Result<Proposals, LlmError> {
        self.propose_now(req)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::llm::{Plan, Side};

    pub(crate) fn request() -> GenerateRequest {
        let segment = |action: &str| Segment::new(format!("he {action}s"), action, 64);
        GenerateRequest {
            plan: Plan {
                segments: vec![segment("walk"), segment("jump")],
                cot: String::new(),
            },
            segment: 1,
            prefix: vec![1, 2, 3],
            segment_tokens: vec![],
            a_dem: vec![
                ("walk".to_string(), vec![1, 2, 3, 1, 2, 3]),
                ("jump".to_string(), vec![10, 11, 12, 13]),
            ],
            s_dem: vec![Demonstration {
                text: "he jumps high".to_string(),
                action: Some("jump".to_string()),
                side: None,
                tokens: vec![10, 11, 14, 13, 999],
            }],
            vocabulary: 64,
            candidates: 6,
            horizon: 4,
            temperature: 0.6,
            top_p: 0.9,
            seed: 7,
        }
    }

    #[test]
    fn the_context_keeps_its_share_and_a_segment_starts_where_its_action_does() {
        let req = request();
        let segment = req.current().unwrap();
        let model = NGram::from_request(&req, segment);
        let p = |dist: &[(Token, f32)], t: Token| {
            dist.iter().find(|(x, _)| *x == t).map_or(0.0, |(_, w)| *w)
        };
        // After 11 the jump went on to 12 or 14 in every own sequence; 2 and
        // 3 follow only in the walk's.
        let after = model.next(Some(11), false);
        let total: f32 = after.iter().map(|(_, w)| w).sum();
        assert!((total - 1.0).abs() < 1e-5, "a distribution: {total}");
        let on = p(&after, 12) + p(&after, 14);
        assert!(on >= BIGRAM_SHARE, "the context keeps its share: {on}");
        let walk_context = model.next(Some(2), false);
        assert!(
            p(&walk_context, 3) < p(&walk_context, 10) + p(&walk_context, 11),
            "a context the action never saw does not outweigh it"
        );
        // At the segment's start what followed the previous segment's last
        // token does not count: the jump starts where jumps start.
        let first = model.next(Some(11), true);
        assert!(
            p(&first, 12) + p(&first, 14) == 0.0 && p(&first, 10) > 0.9,
            "{first:?}"
        );
    }

    #[test]
    fn aligned_candidates_play_the_demonstration_from_where_the_segment_stands() {
        let demo: &[Token] = &[10, 11, 12, 13, 14, 15, 16, 17];
        let mut req = request();
        req.horizon = 2;
        let mut segment = req.current().unwrap().clone();
        let mut rng = Rng::new(1);
        // A segment as long as the demonstration plays it in step.
        segment.frames = 8 * FRAMES_PER_TOKEN;
        req.segment_tokens = vec![];
        assert_eq!(
            aligned(&[demo], &req, &segment, &mut rng),
            Some(vec![10, 11])
        );
        req.segment_tokens = vec![0; 4];
        assert_eq!(
            aligned(&[demo], &req, &segment, &mut rng),
            Some(vec![14, 15])
        );
        // A shorter one goes through it faster and ends at its end.
        segment.frames = 4 * FRAMES_PER_TOKEN;
        req.segment_tokens = vec![0; 2];
        assert_eq!(
            aligned(&[demo], &req, &segment, &mut rng),
            Some(vec![14, 16])
        );
        // A longer one (a count) plays it again.
        segment.frames = 16 * FRAMES_PER_TOKEN;
        req.segment_tokens = vec![0; 7];
        assert_eq!(
            aligned(&[demo], &req, &segment, &mut rng),
            Some(vec![17, 10])
        );
        assert_eq!(aligned(&[], &req, &segment, &mut rng), None);
    }

    #[test]
    fn candidates_follow_the_segments_action_and_the_knobs() {
        let req = request();
        let out = OfflineGenerator.propose_now(&req).unwrap();
        assert_eq!(out.candidates.len(), 6);
        let jump_tokens = [10, 11, 12, 13, 14];
        let own: usize = out
            .candidates
            .iter()
            .flatten()
            .filter(|t| jump_tokens.contains(t))
            .count();
        let all: usize = out.candidates.iter().map(Vec::len).sum();
        assert!(
            own * 10 >= all * 7,
            "{own} of {all} tokens from the jump demos"
        );
        assert!(
            out.candidates
                .iter()
                .all(|c| c.len() == 4 && c.iter().all(|t| *t < 64))
        );
        assert_eq!(OfflineGenerator.propose_now(&req).unwrap(), out, "seeded");
        let other = OfflineGenerator
            .propose_now(&GenerateRequest {
                seed: 8,
                ..req.clone()
            })
            .unwrap();
        assert_ne!(other.candidates, out.candidates);
        let greedy = OfflineGenerator
            .propose_now(&GenerateRequest {
                temperature: 0.0,
                candidates: 1,
                ..req.clone()
            })
            .unwrap();
        assert_eq!(greedy.candidates, vec![vec![10, 11, 12, 13]]);
    }

    #[test]
    fn a_one_sided_segment_draws_only_on_its_side() {
        let mut req = request();
        let demo = |side, tokens: Vec<Token>| Demonstration {
            text: "he jumps on one leg".to_string(),
            action: Some("jump".to_string()),
            side: Some(side),
            tokens,
        };
        req.s_dem = vec![
            demo(Side::Left, vec![20, 21, 22, 23]),
            demo(Side::Right, vec![30, 31, 32, 33]),
        ];
        for (side, own, other) in [(Side::Left, 20..24, 30..34), (Side::Right, 30..34, 20..24)] {
            req.plan.segments[1].detail.side = Some(side);
            let out = OfflineGenerator.propose_now(&req).unwrap();
            let tokens: Vec<Token> = out.candidates.into_iter().flatten().collect();
            assert!(
                tokens.iter().all(|t| !other.contains(t)),
                "{side:?}: {tokens:?}"
            );
            assert!(
                tokens.iter().any(|t| own.contains(t)),
                "{side:?}: {tokens:?}"
            );
            // The action's A_dem, of no known side, gives way to S_dem's side.
            assert!(tokens.iter().all(|t| !(10..14).contains(t)), "{tokens:?}");
        }
    }

    #[test]
    fn top_p_cuts_the_tail_and_temperature_flattens() {
        let dist = vec![(1, 0.7), (2, 0.2), (3, 0.1)];
        let mut rng = Rng::new(1);
        let draws: Vec<Token> = (0..300)
            .map(|_| sample(&dist, 1.0, 0.5, &mut rng).unwrap())
            .collect();
        assert!(draws.iter().all(|t| *t == 1));
        let hot: usize = (0..2000)
            .filter(|_| sample(&dist, 4.0, 1.0, &mut rng) == Some(3))
            .count();
        let cold: usize = (0..2000)
            .filter(|_| sample(&dist, 0.3, 1.0, &mut rng) == Some(3))
            .count();
        assert!(hot > cold * 5 && cold < 40, "hot {hot}, cold {cold}");
    }

    #[test]
    fn a_bad_segment_index_or_no_demonstrations_is_a_clear_error() {
        let req = GenerateRequest {
            segment: 5,
            ..request()
        };
        assert!(matches!(
            OfflineGenerator.propose_now(&req),
            Err(LlmError::NoSegment { index: 5, len: 2 })
        ));
        let empty = GenerateRequest {
            a_dem: vec![],
            s_dem: vec![],
            ..request()
        };
        assert!(
            OfflineGenerator
                .propose_now(&empty)
                .unwrap_err()
                .to_string()
                .contains("no demonstration")
        );
    }
}
