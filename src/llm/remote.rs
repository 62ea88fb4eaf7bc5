//! The planner and generator over an OpenAI-compatible server.
//!
//! A reply that cannot be used gets one re-ask quoting the parse error; if
//! that fails too, the step is done by the offline backend with a warning, so
//! one confused reply never stops a session. A server that does not answer is
//! an error: the person has to know.
use crate::llm::client::{ChatClient, ChatMessage, Sampling};
use crate::llm::offline::{OfflineGenerator, OfflinePlanner, repair};
use crate::llm::parse::{self, ReplyError};
use crate::llm::prompt::{Templates, fine_tuned_prompt};
use crate::llm::{
    GenerateRequest, Generator, GeneratorMode, LlmError, Plan, Planner, Proposals, Segment,
};
use async_trait::async_trait;
use std::sync::Arc;

/// Longest part of an unusable reply quoted in a warning.
const REPLY_SHOWN: usize = 160;

fn reask(error: &ReplyError) -> ChatMessage {
    ChatMessage::user(format!(
        "Your reply could not be used: {error}. Reply again with only the JSON object in the format asked for, and nothing else."
    ))
}

fn shown(reply: &str) -> String {
    reply.chars().take(REPLY_SHOWN).collect()
}

pub struct OpenAiPlanner {
    client: Arc<ChatClient>,
    templates: Arc<Templates>,
    offline: OfflinePlanner,
    temperature: f32,
    top_p: f32,
}

impl OpenAiPlanner {
    /// `offline` supplies the action set (for the prompt and for mapping a
    /// verb to its action) and plans when the model's reply is unusable.
    pub fn new(
        client: Arc<ChatClient>,
        templates: Arc<Templates>,
        offline: OfflinePlanner,
        temperature: f32,
        top_p: f32,
    ) -> OpenAiPlanner {
        OpenAiPlanner {
            client,
            templates,
            offline,
            temperature,
            top_p,
        }
    }

    /// A planned motion as a segment: the model's words kept, the action the
    /// nearest one in the set, flagged when the verb is not the set's own.
    fn segment(&self, motion: &str) -> Option<Segment> {
        let motion = motion.trim();
        let text = match motion.strip_prefix("he ") {
            Some(_) => motion.to_string(),
            None => format!("he {motion}"),
        };
        let found = self.offline.actions().nearest(&text)?;
        let exact = text.to_lowercase().contains(&found.verb.to_lowercase());
        let flag = if exact {
            None
        } else if found.by_head {
            Some(format!(
                "\"{text}\" is not worded as in the action set; read as {}",
                found.name
            ))
        } else {
            Some(format!(
                "\"{text}\" is not in the action set; mapped to the nearest action, {}",
                found.name
            ))
        };
        let mut segment = self.offline.segment_from(&found, text.clone(), &text);
        segment.flag = flag;
        Some(segment)
    }
}

#[async_trait]
impl Planner for OpenAiPlanner {
    fn name(&self) -> String {
        format!("openai:{}", self.client.model())
    }

    async fn plan(&self, text: &str) -> Result<Plan, LlmError> {
        if text.trim().is_empty() {
            return Err(LlmError::EmptyPrompt);
        }
        let prompt = self
            .templates
            .planner_prompt(self.offline.actions().verbs(), text);
        let sampling = Sampling {
            temperature: self.temperature,
            top_p: self.top_p,
            seed: 0,
        };
        let mut messages = vec![ChatMessage::user(prompt)];
        let mut reply = first(self.client.chat(&messages, sampling, 1).await?);
        let mut parsed = parse::planner_reply(&reply);
        if let Err(err) = &parsed {
            messages.push(ChatMessage::assistant(reply.clone()));
            messages.push(reask(err));
            reply = first(self.client.chat(&messages, sampling, 1).await?);
            parsed = parse::planner_reply(&reply);
        }
        match parsed {
            Ok(read) => {
                let segments: Vec<Segment> = read
                    .motions
                    .iter()
                    .filter_map(|m| self.segment(m))
                    .collect();
                if segments.is_empty() {
                    return Err(LlmError::NoAction(read.motions.join(", ")));
                }
                // The model's plan keeps the same posture rules as the offline one.
                let mut plan = Plan {
                    segments,
                    cot: read.cot,
                };
                repair(&mut plan, self.offline.actions());
                Ok(plan)
            }
            Err(err) => {
                let mut plan = self.offline.plan_text(text)?;
                let why = format!(
                    "the model's plan could not be used ({err}; it replied {:?}); planned offline",
                    shown(&reply)
                );
                for segment in &mut plan.segments {
                    segment.flag.get_or_insert_with(|| why.clone());
                }
                plan.cot = format!("{why}. {}", plan.cot);
                Ok(plan)
            }
        }
    }
}

/// `chat` with `n = 1` returns one reply or an error.
fn first(mut replies: Vec<String>) -> String {
    replies.swap_remove(0)
}

pub struct OpenAiGenerator {
    client: Arc<ChatClient>,
    templates: Arc<Templates>,
    mode: GeneratorMode,
    per_reply: usize,
}

impl OpenAiGenerator {
    /// `per_reply`: candidates asked for in each reply of the in-context mode;
    /// the rest of a step's candidates come from further replies (`n`).
    pub fn new(
        client: Arc<ChatClient>,
        templates: Arc<Templates>,
        mode: GeneratorMode,
        per_reply: usize,
    ) -> OpenAiGenerator {
        OpenAiGenerator {
            client,
            templates,
            mode,
            per_reply: per_reply.max(1),
        }
    }

    /// The conversation, the number of replies to ask for, and how many
    /// candidates to keep.
    fn messages(&self, req: &GenerateRequest) -> (Vec<ChatMessage>, usize, usize) {
        match self.mode {
            GeneratorMode::InContext => {
                let wanted = req.candidates.max(1);
                let per_reply = self.per_reply.min(wanted);
                let prompt = self.templates.generator_prompt(req, per_reply);
                (
                    vec![ChatMessage::user(prompt)],
                    wanted.div_ceil(per_reply),
                    wanted,
                )
            }
            GeneratorMode::FineTuned => {
                // The segment's own tokens, as in the training pairs of
                // `icmpg library export-sft` (one clip per segment).
                let segment = req.current().map(|s| s.text.as_str()).unwrap_or_default();
                let prompt = fine_tuned_prompt(segment, &req.segment_tokens, req.horizon);
                (vec![ChatMessage::user(prompt)], 1, 1)
            }
        }
    }
}

/// Replies read into candidates, counting dropped tokens; the first parse
/// error is kept for the re-ask.
fn read_replies(
    replies: &[String],
    req: &GenerateRequest,
    out: &mut Proposals,
) -> Option<(ReplyError, String)> {
    let mut first_error = None;
    let horizon = req.horizon.max(1);
    for reply in replies {
        match parse::generator_reply(reply, req.vocabulary) {
            Ok(read) => {
                out.dropped_tokens += read.dropped.len();
                if !read.dropped.is_empty() {
                    out.warnings.push(format!(
                        "dropped {} token(s) not in the codebook: {}",
                        read.dropped.len(),
                        read.dropped
                            .iter()
                            .take(5)
                            .cloned()
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                }
                out.candidates
                    .extend(read.candidates.into_iter().map(|mut c| {
                        c.truncate(horizon);
                        c
                    }));
            }
            Err(err) => {
                first_error.get_or_insert((err, reply.clone()));
            }
        }
    }
    first_error
}

#[async_trait]
impl Generator for OpenAiGenerator {
    fn name(&self) -> String {
        match self.mode {
            GeneratorMode::InContext => format!("openai:{}", self.client.model()),
            GeneratorMode::FineTuned => format!("openai:{} (fine-tuned)", self.client.model()),
        }
    }

    async fn propose(&self, req: &GenerateRequest) -> Result<Proposals, LlmError> {
        if req.current().is_none() {
            return Err(LlmError::NoSegment {
                index: req.segment,
                len: req.plan.segments.len(),
            });
        }
        let (mut messages, n, keep) = self.messages(req);
        let sampling = Sampling {
            temperature: req.temperature,
            top_p: req.top_p,
            seed: req.seed,
        };
        let replies = self.client.chat(&messages, sampling, n).await?;
        let mut out = Proposals::default();
        let mut error = read_replies(&replies, req, &mut out);
        if out.candidates.is_empty()
            && let Some((err, reply)) = &error
        {
            messages.push(ChatMessage::assistant(reply.clone()));
            messages.push(reask(err));
            let again = self.client.chat(&messages, sampling, 1).await?;
            error = read_replies(&again, req, &mut out);
        }
        if out.candidates.is_empty() {
            let why = match &error {
                Some((err, reply)) => format!("{err}; it replied {:?}", shown(reply)),
                None => "the replies held no candidates".to_string(),
            };
            let mut offline = OfflineGenerator.propose_now(req)?;
            offline.dropped_tokens += out.dropped_tokens;
            offline.warnings = out.warnings;
            offline.warnings.push(format!(
                "the model's candidates could not be used ({why}); this step was sampled offline"
            ));
            return Ok(offline);
        }
        out.candidates.truncate(keep);
        Ok(out)
    }
}
