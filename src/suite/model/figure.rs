//! The suite's figures: what an experiment's figure plots (curves of a metric, a
//! sensitivity figure, a performance profile, learned policies) and its filter and facet.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A figure of learning curves.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FigureSpec {
    /// Figure title.
    #[serde(default)]
    pub title: Option<String>,
    /// Parameter path with one panel per value (e.g. `repetitions`, `max_episode_length`).
    #[serde(default)]
    pub facet: Option<String>,
    /// Only configurations whose parameters have these values (path -> value).
    #[serde(default)]
    pub filter: BTreeMap<String, serde_json::Value>,
    /// What to plot: `reward` per timestep (default), or `episodes` completed against
    /// timesteps, or `return` per episode (episode-indexed), or `indicator`, or
    /// `episode_length` (steps per episode), or `cumulative_reward` against timesteps.
    #[serde(default)]
    pub metric: CurveMetric,
    /// A sensitivity figure instead of curves: the experiment's summary metric (with its
    /// interval) against this swept numeric parameter (e.g. `policy.epsilon`), one line per
    /// combination of the other swept parameters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivity: Option<String>,
    /// A sensitivity figure's x axis: logarithmic (`true`) or linear (`false`, as the
    /// book's step-size figures). Default: logarithmic for a geometric sweep (positive
    /// values spanning a factor of 8 or more), else linear.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_scale: Option<bool>,
    /// A performance profile instead of curves (Agarwal et al. 2021): for each threshold,
    /// the fraction of repetitions whose summary metric exceeds it, one line per
    /// configuration (those with the most repetitions, after `filter`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub performance_profile: bool,
    /// Learned-policy figures instead of curves, for environments with a map: for each
    /// configuration (after `filter`), the greedy policy and the Q-values of repetition
    /// 1's final Q-table drawn on the grid of a gridworld (`windy_gridworld`, `grid_map`,
    /// `frozen_lake`, `cliff_walking`), or the greedy policy drawn as panels on `taxi`
    /// (one map per passenger location and destination) and `blackjack` (Sutton & Barto
    /// Figure 5.2).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub learned_policy: bool,
    /// With `metric: indicator`: the name of one of the experiment's `indicators`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub indicator: Option<String>,
}

/// The curve a figure plots.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CurveMetric {
    /// Mean reward per timestep (the course's metric).
    #[default]
    Reward,
    /// Episodes completed against timesteps (Sutton & Barto, Figure 6.3).
    Episodes,
    /// Sum of rewards per episode, against episodes (Sutton & Barto, Example 6.6).
    Return,
    /// The fraction of repetitions in which an indicator (named by the figure's
    /// `indicator`) holds, against timesteps or episodes (Figures 2.2 and 6.5).
    Indicator,
    /// Prediction learners: the RMS error of the estimated state values against the true
    /// values, over the non-terminal states, after every episode (Example 6.2).
    RmsError,
    /// Steps per episode, against episodes (episode budgets; Sutton & Barto, Figure 8.2).
    EpisodeLength,
    /// Cumulative reward, against timesteps, unsmoothed (Figures 8.4 and 8.5).
    CumulativeReward,
}
