//! The built-in library held against real mocap: for every built-in action
//! with captured counterparts, each kinematic statistic of the authored clips
//! beside the range the captures span.

use super::Library;
use super::stats::{self, Family};
use crate::motion::Motion;
use serde::Serialize;
use std::collections::BTreeMap;

/// A captured clip, already matched to the built-in action it shows.
#[derive(Debug, Clone)]
pub struct RealClip {
    /// The clip's own label ("walk-back").
    pub label: String,
    /// Its style, where the file name gives one ("tired").
    pub style: String,
    pub action: String,
    pub motion: Motion,
}

/// Where the captured clips' values of one statistic lie.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    pub min: f32,
    pub median: f32,
    pub max: f32,
    /// Captured clips measured.
    pub clips: usize,
}

impl Spread {
    fn of(values: &[f32]) -> Option<Spread> {
        let mut v: Vec<f32> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f32::total_cmp);
        let median = if v.len() % 2 == 1 {
            v[v.len() / 2]
        } else {
            (v[v.len() / 2 - 1] + v[v.len() / 2]) / 2.0
        };
        Some(Spread {
            min: v[0],
            median,
            max: v[v.len() - 1],
            clips: v.len(),
        })
    }

    /// How far outside [min, max] still counts as inside: 5% of the median,
    /// and a quarter of it where fewer than three captures stand for how
    /// people do it (one actor's take is not a range).
    pub fn tolerance(&self) -> f32 {
        let share = if self.clips < 3 { 0.25 } else { 0.05 };
        share * self.median.abs()
    }

    pub fn contains(&self, value: f32) -> bool {
        let t = self.tolerance();
        value >= self.min - t && value <= self.max + t
    }
}

/// One statistic of one action.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StatRow {
    pub name: &'static str,
    pub unit: &'static str,
    /// The action's default (neutral) variation.
    pub builtin: f32,
    /// Lowest and highest over all the action's built-in variations.
    pub variations: [f32; 2],
    pub real: Spread,
    /// `builtin` lies within the real range (with its tolerance).
    pub inside: bool,
}

/// One built-in action against its captures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ActionReport {
    pub action: String,
    pub family: Family,
    /// The captured labels matched to it.
    pub labels: Vec<String>,
    pub real_clips: usize,
    /// Captures whose statistics could not be measured (too short, no steps).
    pub unmeasured: Vec<String>,
    pub rows: Vec<StatRow>,
}

impl ActionReport {
    pub fn outside(&self) -> impl Iterator<Item = &StatRow> {
        self.rows.iter().filter(|r| !r.inside)
    }
}

/// Every built-in action of `builtin` that `real` has clips of, in action
/// order, with each statistic of its family.
pub fn calibrate(builtin: &Library, real: &[RealClip]) -> Vec<ActionReport> {
    let mut by_action: BTreeMap<&str, Vec<&RealClip>> = BTreeMap::new();
    for clip in real {
        by_action
            .entry(clip.action.as_str())
            .or_default()
            .push(clip);
    }
    by_action
        .into_iter()
        .filter_map(|(action, clips)| report(builtin, action, &clips))
        .collect()
}

fn report(builtin: &Library, action: &str, real: &[&RealClip]) -> Option<ActionReport> {
    let family = Family::of_action(action)?;
    let authored: Vec<(&str, stats::Stats)> = builtin
        .clips
        .iter()
        .filter(|c| c.action.as_deref() == Some(action))
        .filter_map(|c| Some((c.name.as_str(), stats::measure(&c.motion, family)?)))
        .collect();
    let default = authored
        .iter()
        .find(|(name, _)| name.ends_with("_neutral") || name.ends_with("_neutral_right"))
        .or(authored.first())?;
    let mut unmeasured = Vec::new();
    let mut measured = Vec::new();
    for clip in real {
        match stats::measure(&clip.motion, family) {
            Some(s) => measured.push(s),
            None => unmeasured.push(format!("{} ({})", clip.label, clip.style)),
        }
    }
    let rows = default
        .1
        .iter()
        .filter_map(|(&name, &value)| {
            let values: Vec<f32> = measured
                .iter()
                .filter_map(|s| s.get(name).copied())
                .collect();
            let real = Spread::of(&values)?;
            let (lo, hi) = authored
                .iter()
                .filter_map(|(_, s)| s.get(name).copied())
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                });
            Some(StatRow {
                name,
                unit: stats::unit(name),
                builtin: value,
                variations: [lo, hi],
                real,
                inside: real.contains(value),
            })
        })
        .collect();
    let mut labels: Vec<String> = real.iter().map(|c| c.label.clone()).collect();
    labels.sort();
    labels.dedup();
    Some(ActionReport {
        action: action.to_string(),
        family,
        labels,
        real_clips: real.len(),
        unmeasured,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spread_is_widened_by_its_tolerance() {
        let s = Spread::of(&[1.0, 2.0, 3.0, 10.0]).unwrap();
        assert_eq!((s.min, s.median, s.max, s.clips), (1.0, 2.5, 10.0, 4));
        assert!(s.contains(0.9) && !s.contains(0.8));
        let one = Spread::of(&[2.0]).unwrap();
        assert!(one.contains(2.4) && !one.contains(2.6));
        assert!(Spread::of(&[f32::NAN]).is_none());
    }

    #[test]
    fn the_built_in_walk_against_itself_lies_inside() {
        let lib = Library::builtin();
        let real: Vec<RealClip> = lib
            .clips
            .iter()
            .filter(|c| c.action.as_deref() == Some("walk_forward"))
            .map(|c| RealClip {
                label: "walk".into(),
                style: c.name.clone(),
                action: "walk_forward".into(),
                motion: c.motion.clone(),
            })
            .collect();
        let reports = calibrate(&lib, &real);
        assert_eq!(reports.len(), 1);
        let walk = &reports[0];
        assert_eq!(walk.family, Family::Gait);
        assert!(walk.rows.len() >= 8, "{walk:?}");
        assert_eq!(walk.outside().count(), 0, "{walk:?}");
        // Against a walk twice as fast, speed is flagged.
        let fast: Vec<RealClip> = real
            .iter()
            .map(|c| RealClip {
                // The same frames played at twice the rate.
                motion: {
                    let mut m = c.motion.clone();
                    m.fps *= 2.0;
                    m
                },
                ..c.clone()
            })
            .collect();
        let flagged = calibrate(&lib, &fast);
        let speed = flagged[0].rows.iter().find(|r| r.name == "speed").unwrap();
        assert!(!speed.inside, "{speed:?}");
    }
}
