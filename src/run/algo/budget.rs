//! A learning repetition's budget: its timesteps or episodes, and the episode length cap.

use serde::{Deserialize, Serialize};

/// How long a learning repetition runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Budget {
    /// Total environment steps across episodes (the course's `n_timesteps`).
    pub timesteps: Option<u64>,
    /// Number of episodes, for episode-indexed experiments (Sutton & Barto's figures).
    pub episodes: Option<u64>,
    /// Episodes are truncated (the environment reset) after this many steps.
    pub max_episode_length: Option<u64>,
}

impl Budget {
    /// Whether the budget is spent after `timesteps` steps and `episodes` episodes.
    #[inline(always)]
    pub fn spent(&self, timesteps: u64, episodes: u64) -> bool {
        self.timesteps.is_some_and(|b| timesteps >= b)
            || self.episodes.is_some_and(|b| episodes >= b)
    }

    /// The episode length cap (`u64::MAX` when there is none).
    #[inline(always)]
    pub fn max_len(&self) -> u64 {
        self.max_episode_length.unwrap_or(u64::MAX)
    }

    /// A budget of `n` timesteps without an episode cap.
    pub fn timesteps(n: u64) -> Self {
        Budget {
            timesteps: Some(n),
            episodes: None,
            max_episode_length: None,
        }
    }

    /// A budget of `n` episodes without an episode cap.
    pub fn episodes(n: u64) -> Self {
        Budget {
            timesteps: None,
            episodes: Some(n),
            max_episode_length: None,
        }
    }
}
