//! The episode buffers of the episode-wise methods (n-step, Monte Carlo, the
//! prediction learners): one episode collected with the behaviour policy.

use crate::run::algo::{Budget, row_of};
use crate::run::env::Environment;
use crate::run::outcome::Recorder;
use crate::run::policy::Policy;
use crate::run::rng::RunRng;

/// One episode collected by the episode-wise methods (n-step, Monte Carlo). The buffers
/// are allocated once per repetition and reused.
#[derive(Default)]
pub(crate) struct Episode {
    /// `s_0 .. s_T` (one more than the actions: the last is the state the episode ended in).
    pub states: Vec<usize>,
    pub actions: Vec<usize>,
    pub rewards: Vec<f64>,
    /// Whether `s_T` is terminal (not truncated by the length cap or the budget).
    pub terminated: bool,
}

impl Episode {
    /// Collect one episode from the start with the behaviour policy on the current `q`:
    /// at most `max_episode_length` steps, stopping early at a terminal state or when the
    /// timestep budget runs out. Records every reward and the episode's end.
    #[allow(clippy::too_many_arguments)]
    pub fn collect<E: Environment, P: Policy>(
        &mut self,
        env: &E,
        policy: &mut P,
        q: &[f64],
        budget: &Budget,
        episodes: u64,
        rec: &mut Recorder,
        rng: &mut RunRng,
    ) {
        let na = env.n_actions();
        self.states.clear();
        self.actions.clear();
        self.rewards.clear();
        self.terminated = false;
        let max_len = budget.max_len();
        let mut s = env.reset(rng);
        while (self.rewards.len() as u64) < max_len && !budget.spent(rec.timesteps(), episodes) {
            let a = policy.select(s, row_of(q, env, s, na), rng);
            let st = env.step_at(s, a, rec.timesteps(), rng);
            rec.step(s, a, st.reward);
            self.states.push(s);
            self.actions.push(a);
            self.rewards.push(st.reward);
            s = st.next;
            if st.terminal {
                self.terminated = true;
                break;
            }
        }
        self.states.push(s);
        rec.end_episode(self.terminated);
    }
}
