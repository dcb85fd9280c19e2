//! The episode loop for an agent that chooses its own actions (an external program).
//!
//! rlsuite keeps everything that makes runs comparable: the environment and its
//! generator, the budget, truncation at `max_episode_length` and the recording of every
//! reward ([`Recorder`]). The agent sees only state indices, rewards and episode ends,
//! through the RL-Glue-shaped [`Agent`] trait. Every call may fail (the agent crashed,
//! hung, answered garbage); the loop then stops and says where ([`AgentFailure`]).

use crate::run::algo::Budget;
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::rng::RunRng;
use serde::{Deserialize, Serialize};

/// What an agent is told at the start of a repetition.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentInit {
    pub n_states: usize,
    pub n_actions: usize,
    /// The agent's own seed (drawn from the repetition's generator).
    pub seed: u64,
    pub repetition: u32,
    pub gamma: Option<f64>,
}

/// Why a call to an agent failed.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentError {
    pub message: String,
    /// The offending line the agent wrote, if any.
    pub line: Option<String>,
}

impl AgentError {
    pub fn new(message: impl Into<String>) -> Self {
        AgentError {
            message: message.into(),
            line: None,
        }
    }
}

/// An agent, RL-Glue shaped. Actions are plain indices; the loop checks their range.
pub trait Agent {
    /// Reset for a new repetition.
    fn init(&mut self, init: &AgentInit) -> Result<(), AgentError>;
    /// The first state of an episode; returns the first action.
    fn start(&mut self, state: usize) -> Result<usize, AgentError>;
    /// The reward of the last action and the next state; returns the next action.
    fn step(&mut self, reward: f64, state: usize) -> Result<usize, AgentError>;
    /// The episode's last reward and state: `terminal`, or truncated (it may bootstrap).
    fn end(&mut self, reward: f64, state: usize, terminal: bool) -> Result<(), AgentError>;
    /// The end of the repetition; the agent may hand back its Q-table.
    fn close(&mut self) -> Result<Option<Vec<f64>>, AgentError>;
}

/// The phase of a repetition skipped after an earlier failure of its configuration.
pub const SKIPPED: &str = "skipped";

/// A failed repetition: where it failed and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentFailure {
    pub repetition: u32,
    /// Environment steps completed when it failed.
    pub step: u64,
    /// `init`, `start`, `step`, `end` or `close`.
    pub phase: String,
    pub message: String,
    /// The offending line the agent wrote, if any.
    pub line: Option<String>,
    /// The tail of the agent's stderr (filled in by the process side).
    pub stderr: String,
}

/// Run one repetition of `agent` on `env` under `budget`, reporting to `rec` (which may
/// record indicators). An action must be one of the state's own (`env.actions(s)`).
pub fn run<E: Environment, A: Agent>(
    env: &E,
    agent: &mut A,
    budget: &Budget,
    gamma: Option<f64>,
    repetition: u32,
    mut rec: Recorder,
    rng: &mut RunRng,
) -> Result<LearningOutcome, AgentFailure> {
    let (ns, na) = (env.n_states(), env.n_actions());
    let fail = |phase: &str, step: u64, e: AgentError| AgentFailure {
        repetition,
        step,
        phase: phase.into(),
        message: e.message,
        line: e.line,
        stderr: String::new(),
    };
    let check = |a: usize, s: usize, phase: &str, step: u64| {
        let k = env.actions(s);
        if a < k {
            Ok(a)
        } else {
            Err(fail(
                phase,
                step,
                AgentError {
                    message: if k == na {
                        format!("action {a} out of range: expected 0 to {}", na - 1)
                    } else {
                        format!(
                            "action {a} out of range in state {s}: expected 0 to {}",
                            k.saturating_sub(1)
                        )
                    },
                    line: Some(a.to_string()),
                },
            ))
        }
    };
    let init = AgentInit {
        n_states: ns,
        n_actions: na,
        seed: rng.next_u64(),
        repetition,
        gamma,
    };
    agent.init(&init).map_err(|e| fail("init", 0, e))?;
    let (max_len, mut episodes) = (budget.max_len(), 0u64);
    while !budget.spent(rec.timesteps(), episodes) {
        let mut s = env.reset(rng);
        let t = rec.timesteps();
        let mut a = agent.start(s).map_err(|e| fail("start", t, e))?;
        a = check(a, s, "start", t)?;
        let mut len = 0u64;
        loop {
            let st = env.step_at(s, a, rec.timesteps(), rng);
            rec.step(s, a, st.reward);
            len += 1;
            let t = rec.timesteps();
            if st.terminal || len >= max_len || budget.spent(t, episodes) {
                agent
                    .end(st.reward, st.next, st.terminal)
                    .map_err(|e| fail("end", t, e))?;
                rec.end_episode(st.terminal);
                episodes += 1;
                break;
            }
            a = agent
                .step(st.reward, st.next)
                .map_err(|e| fail("step", t, e))?;
            a = check(a, st.next, "step", t)?;
            s = st.next;
        }
    }
    let t = rec.timesteps();
    let q = agent.close().map_err(|e| fail("close", t, e))?;
    let q = match q {
        Some(q) if q.len() != ns * na => {
            return Err(fail(
                "close",
                t,
                AgentError::new(format!(
                    "the Q-table has {} numbers, expected {ns} x {na} = {}",
                    q.len(),
                    ns * na
                )),
            ));
        }
        Some(q) => q,
        None => Vec::new(),
    };
    Ok(rec.finish(q))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::env::windy::{WindyGridworld, WindyParams};

    /// A scripted agent that logs its calls.
    struct Tabular {
        q: Vec<f64>,
        na: usize,
        last: (usize, usize),
        calls: Vec<&'static str>,
        fail_at: Option<u64>,
        steps: u64,
    }

    impl Agent for Tabular {
        fn init(&mut self, i: &AgentInit) -> Result<(), AgentError> {
            self.q = vec![0.0; i.n_states * i.n_actions];
            self.na = i.n_actions;
            self.calls.push("init");
            Ok(())
        }
        fn start(&mut self, s: usize) -> Result<usize, AgentError> {
            self.calls.push("start");
            self.last = (s, 0);
            Ok(0)
        }
        fn step(&mut self, _r: f64, s: usize) -> Result<usize, AgentError> {
            self.steps += 1;
            if Some(self.steps) == self.fail_at {
                return Err(AgentError::new("boom"));
            }
            self.last = (s, (s + self.steps as usize) % self.na);
            Ok(self.last.1)
        }
        fn end(&mut self, _r: f64, _s: usize, terminal: bool) -> Result<(), AgentError> {
            self.calls.push(if terminal {
                "end-terminal"
            } else {
                "end-truncated"
            });
            Ok(())
        }
        fn close(&mut self) -> Result<Option<Vec<f64>>, AgentError> {
            self.calls.push("close");
            Ok(Some(self.q.clone()))
        }
    }

    fn agent() -> Tabular {
        Tabular {
            q: vec![],
            na: 0,
            last: (0, 0),
            calls: vec![],
            fail_at: None,
            steps: 0,
        }
    }

    fn env() -> WindyGridworld {
        WindyGridworld::new(&serde_json::from_str::<WindyParams>("{}").unwrap())
    }

    #[test]
    fn loop_owns_budget_truncation_and_recording() {
        let env = env();
        let budget = Budget {
            timesteps: Some(250),
            episodes: None,
            max_episode_length: Some(100),
        };
        let mut a = agent();
        let out = run(
            &env,
            &mut a,
            &budget,
            None,
            0,
            Recorder::new(),
            &mut RunRng::seed_from_u64(1),
        )
        .unwrap();
        assert_eq!(out.rewards.len(), 250);
        let lengths: Vec<u64> = out.episodes.iter().map(|e| e.length).collect();
        assert_eq!(lengths.iter().sum::<u64>(), 250);
        assert!(lengths.iter().all(|&l| l <= 100));
        assert_eq!(a.calls.first(), Some(&"init"));
        assert_eq!(a.calls.last(), Some(&"close"));
        // Every episode has a start and an end; the budget's end truncates the last.
        let starts = a.calls.iter().filter(|c| **c == "start").count();
        let ends = a.calls.iter().filter(|c| c.starts_with("end")).count();
        assert_eq!((starts, ends), (out.episodes.len(), out.episodes.len()));
        assert_eq!(a.calls[a.calls.len() - 2], "end-truncated");
        assert_eq!(out.q.len(), env.n_states() * env.n_actions());
    }

    #[test]
    fn the_loop_records_indicators() {
        use crate::run::indicator::{IndicatorKind, IndicatorSpec, Per, Ref, compile};
        let env = env();
        // The scripted agent's first action is 0, taken in the start state.
        let start = env.reset(&mut RunRng::seed_from_u64(1));
        let spec = |per| IndicatorSpec {
            name: "first".into(),
            kind: IndicatorKind::ActionTaken,
            state: Some(Ref::Index(start)),
            action: Some(Ref::Index(0)),
            per,
        };
        let specs = [spec(Per::Step), spec(Per::Episode)];
        let rec = Recorder::with_indicators(compile(&specs, &env, 1.0).unwrap(), env.n_actions());
        let budget = Budget {
            timesteps: Some(250),
            episodes: None,
            max_episode_length: Some(100),
        };
        let out = run(
            &env,
            &mut agent(),
            &budget,
            None,
            0,
            rec,
            &mut RunRng::seed_from_u64(1),
        )
        .unwrap();
        let [per_step, per_episode] = &out.indicators[..] else {
            panic!("{:?}", out.indicators)
        };
        assert_eq!(per_step.len(), 250);
        assert_eq!(per_episode.len(), out.episodes.len() as u64);
        // Every episode starts with action 0 in the start state.
        assert_eq!(per_episode.runs, vec![0, out.episodes.len() as u64]);
        assert!(per_step.runs.len() >= 2 && per_step.runs[1] >= 1);
    }

    #[test]
    fn failures_say_where() {
        let env = env();
        let mut a = agent();
        a.fail_at = Some(7);
        let e = run(
            &env,
            &mut a,
            &Budget::timesteps(50),
            None,
            3,
            Recorder::new(),
            &mut RunRng::seed_from_u64(1),
        )
        .unwrap_err();
        assert_eq!((e.repetition, e.step, e.phase.as_str()), (3, 7, "step"));
        assert_eq!(e.message, "boom");
    }

    #[test]
    fn out_of_range_actions_fail() {
        struct Bad;
        impl Agent for Bad {
            fn init(&mut self, _: &AgentInit) -> Result<(), AgentError> {
                Ok(())
            }
            fn start(&mut self, _: usize) -> Result<usize, AgentError> {
                Ok(99)
            }
            fn step(&mut self, _: f64, _: usize) -> Result<usize, AgentError> {
                Ok(0)
            }
            fn end(&mut self, _: f64, _: usize, _: bool) -> Result<(), AgentError> {
                Ok(())
            }
            fn close(&mut self) -> Result<Option<Vec<f64>>, AgentError> {
                Ok(None)
            }
        }
        let e = run(
            &env(),
            &mut Bad,
            &Budget::timesteps(5),
            None,
            0,
            Recorder::new(),
            &mut RunRng::seed_from_u64(1),
        )
        .unwrap_err();
        assert!(e.message.contains("out of range"), "{e:?}");
        assert_eq!(e.line.as_deref(), Some("99"));
    }
}
