//! The native reference agent, the agent's side of the protocol (docs/src/agent-protocol.md):
//! tabular Q-learning with epsilon-greedy exploration, seeded from `init`. It measures the
//! protocol's own cost (a Python agent adds its interpreter's) and is a reference for
//! agents written in compiled languages.
//!
//! It ships inside the `rlsuite` binary, so a suite reaches it wherever cargo or
//! `cargo install` put that binary: `command: ["{rlsuite}", native-agent]` (the
//! `{rlsuite}` placeholder is the running executable; `crate::suite::agent`). The
//! `native_agent` binary (`src/bin/native_agent.rs`) is the same agent on its own.
//!
//! It takes the shared-memory transport when rlsuite offers it (`ready shm`; the
//! protocol's "Shared memory" section), so a step costs no system call; with
//! `--pipes` as its argument it stays on the pipes.
//!
//! Parameters (`algorithm.params`): `epsilon` (0.1), `learning_rate` (0.1), `gamma`
//! (1.0).

use crate::exec::agent::shm::{Region, Slot, Wake};
use crate::run::rng::RunRng;
use std::io::{BufRead, Write};

struct QLearning {
    q: Vec<f64>,
    na: usize,
    epsilon: f64,
    alpha: f64,
    gamma: f64,
    rng: RunRng,
    s: usize,
    a: usize,
}

impl QLearning {
    fn select(&mut self, s: usize) -> usize {
        if self.rng.uniform() < self.epsilon {
            return self.rng.below(self.na);
        }
        let row = &self.q[s * self.na..(s + 1) * self.na];
        let m = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let ties = row.iter().filter(|&&v| v == m).count();
        let mut k = if ties > 1 { self.rng.below(ties) } else { 0 };
        for (a, &v) in row.iter().enumerate() {
            if v == m {
                if k == 0 {
                    return a;
                }
                k -= 1;
            }
        }
        0
    }

    fn update(&mut self, r: f64, s2: usize, terminal: bool) {
        let na = self.na;
        let target = if terminal {
            r
        } else {
            let row = &self.q[s2 * na..(s2 + 1) * na];
            r + self.gamma * row.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        };
        let i = self.s * na + self.a;
        self.q[i] += self.alpha * (target - self.q[i]);
    }
}

/// A number of the params' flat JSON object (a tiny scan keeps this std-only).
fn param(params: &str, key: &str, default: f64) -> f64 {
    let pat = format!("\"{key}\":");
    params
        .find(&pat)
        .and_then(|i| {
            let rest = &params[i + pat.len()..];
            let end = rest.find([',', '}']).unwrap_or(rest.len());
            rest[..end].trim().parse().ok()
        })
        .unwrap_or(default)
}

/// Answer one message: `Ok(Some(line))`, `Ok(None)` for `end`, or an error.
fn answer(line: &str, agent: &mut Option<QLearning>) -> Result<Option<String>, String> {
    let words: Vec<&str> = line.split_ascii_whitespace().collect();
    let num = |i: usize, what: &str| -> Result<f64, String> {
        words
            .get(i)
            .and_then(|x| x.parse::<f64>().ok())
            .ok_or_else(|| format!("expected {what}"))
    };
    let int = |i: usize, what: &str| -> Result<u64, String> {
        words
            .get(i)
            .and_then(|x| x.parse::<u64>().ok())
            .ok_or_else(|| format!("expected {what}"))
    };
    match (words.first().copied().unwrap_or(""), agent.as_mut()) {
        ("init", _) => {
            let v = int(1, "a version")?;
            if v != 1 {
                return Err(format!("protocol version {v}, expected 1"));
            }
            let (ns, na) = (int(2, "n_states")? as usize, int(3, "n_actions")? as usize);
            let seed = int(4, "a seed")?;
            let params = line.splitn(8, ' ').nth(7).unwrap_or("{}");
            let gamma = param(params, "gamma", num(6, "gamma").unwrap_or(1.0));
            *agent = Some(QLearning {
                q: vec![0.0; ns * na],
                na,
                epsilon: param(params, "epsilon", 0.1),
                alpha: param(params, "learning_rate", 0.1),
                gamma,
                rng: RunRng::seed_from_u64(seed),
                s: 0,
                a: 0,
            });
            Ok(Some("ready".into()))
        }
        ("start", Some(a)) => {
            a.s = int(1, "a state")? as usize;
            a.a = a.select(a.s);
            Ok(Some(a.a.to_string()))
        }
        ("step", Some(a)) => {
            let (r, s2) = (num(1, "a reward")?, int(2, "a state")? as usize);
            a.update(r, s2, false);
            a.s = s2;
            a.a = a.select(s2);
            Ok(Some(a.a.to_string()))
        }
        ("end", Some(a)) => {
            let (r, s2) = (num(1, "a reward")?, int(2, "a state")? as usize);
            a.update(r, s2, words.get(3) == Some(&"terminal"));
            Ok(None)
        }
        ("close", Some(a)) => {
            let mut s = String::from("q");
            for v in &a.q {
                s.push_str(&format!(" {v:e}"));
            }
            Ok(Some(s))
        }
        (other, _) => Err(format!("unexpected message `{other}`")),
    }
}

/// One repetition's messages through shared memory, from the first `start` to `close`
/// (whose answer goes to stdout). `Ok(false)`: rlsuite went away.
/// `last` is the number of rlsuite's last message, read before answering `ready shm`.
fn over_shm(
    region: &Region,
    mut last: u32,
    agent: &mut Option<QLearning>,
    out: &mut impl Write,
) -> Result<bool, String> {
    let mut msg = Vec::with_capacity(128);
    loop {
        let want = last.wrapping_add(1);
        if region.wait(Slot::ToAgent, want, 0, &mut || {}) == Wake::Pipe {
            return Ok(false);
        }
        last = want;
        region.read(Slot::ToAgent, &mut msg);
        let text = std::str::from_utf8(&msg).map_err(|_| "a message that is not UTF-8")?;
        let mut reply = None;
        for line in text.lines() {
            reply = answer(line, agent)?;
            if line == "close" {
                let q = reply.unwrap_or_default();
                return Ok(writeln!(out, "{q}").and_then(|_| out.flush()).is_ok());
            }
        }
        if let Some(a) = reply {
            region
                .send(Slot::FromAgent, want, a.as_bytes())
                .map_err(|_| "an answer longer than the shared memory")?;
        }
    }
}

/// Serve the protocol on stdin and stdout until rlsuite closes them; `pipes` refuses the
/// shared-memory transport. Exits the process with status 1 after answering `error`.
pub fn serve(pipes: bool) {
    let mut input = std::io::stdin().lock();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let shm = if pipes { None } else { Region::from_env() };
    let mut agent = None;
    let mut line = String::new();
    loop {
        line.clear();
        match input.read_line(&mut line) {
            Ok(0) | Err(_) => return,
            Ok(_) => {}
        }
        let r = answer(line.trim_end(), &mut agent).and_then(|a| match (&shm, a) {
            (Some(region), Some(ready)) if ready == "ready" => {
                // Before answering: the first message may follow at once.
                let last = region.seq(Slot::ToAgent);
                if writeln!(out, "ready shm")
                    .and_then(|_| out.flush())
                    .is_err()
                {
                    return Ok(false);
                }
                over_shm(region, last, &mut agent, &mut out)
            }
            (_, None) => Ok(true),
            (_, Some(r)) => Ok(writeln!(out, "{r}").and_then(|_| out.flush()).is_ok()),
        });
        match r {
            Ok(true) => {}
            Ok(false) => return,
            Err(e) => {
                let _ = writeln!(out, "error {e}").and_then(|_| out.flush());
                std::process::exit(1);
            }
        }
    }
}
