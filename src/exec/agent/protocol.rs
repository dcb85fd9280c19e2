//! The agent protocol's messages (version [`VERSION`], `docs/src/agent-protocol.md`): what
//! rlsuite writes and how the agent's answers are read. Plain tokens, one message per
//! line; numbers in Rust's shortest round-trip formatting, so a reward or Q-value
//! crosses the pipe exactly.

use crate::run::agent::{AgentError, AgentInit};
use std::io::Write;

/// The protocol version sent in `init`.
pub const VERSION: u32 = 1;

/// `init <version> <n_states> <n_actions> <seed> <repetition> <gamma|-> <params JSON>`.
pub fn init(out: &mut Vec<u8>, i: &AgentInit, params_json: &str) {
    let _ = write!(
        out,
        "init {VERSION} {} {} {} {} ",
        i.n_states, i.n_actions, i.seed, i.repetition
    );
    match i.gamma {
        Some(g) => num(out, g),
        None => out.push(b'-'),
    }
    let _ = writeln!(out, " {params_json}");
}

/// A number, shortest round-trip digits: plain decimal for ordinary magnitudes, exponent
/// form (`1e-300`) for tiny or huge ones, so a line stays short.
#[inline]
fn num(out: &mut Vec<u8>, x: f64) {
    let a = x.abs();
    let _ = if a == 0.0 || (1e-4..1e15).contains(&a) {
        write!(out, "{x}")
    } else {
        write!(out, "{x:e}")
    };
}

/// `start <state>`.
#[inline]
pub fn start(out: &mut Vec<u8>, s: usize) {
    let _ = writeln!(out, "start {s}");
}

/// `step <reward> <state>`.
#[inline]
pub fn step(out: &mut Vec<u8>, r: f64, s: usize) {
    out.extend_from_slice(b"step ");
    num(out, r);
    let _ = writeln!(out, " {s}");
}

/// `end <reward> <state> terminal|truncated`.
#[inline]
pub fn end(out: &mut Vec<u8>, r: f64, s: usize, terminal: bool) {
    out.extend_from_slice(b"end ");
    num(out, r);
    let _ = writeln!(
        out,
        " {s} {}",
        if terminal { "terminal" } else { "truncated" }
    );
}

/// `close`.
pub fn close(out: &mut Vec<u8>) {
    out.extend_from_slice(b"close\n");
}

/// Shorten an offending line for a message.
pub fn excerpt(line: &[u8]) -> String {
    let s = String::from_utf8_lossy(line);
    let s = s.trim_end_matches(['\r', '\n']);
    if s.chars().count() > 200 {
        format!("{}...", s.chars().take(200).collect::<String>())
    } else {
        s.to_string()
    }
}

fn bad(what: &str, line: &[u8]) -> AgentError {
    let text = excerpt(line);
    if let Some(msg) = text.strip_prefix("error ") {
        return AgentError {
            message: format!("the agent reported an error: {msg}"),
            line: Some(text.clone()),
        };
    }
    AgentError {
        message: format!("expected {what}"),
        line: Some(text),
    }
}

/// An action: a non-negative integer alone on its line (range checked by the loop).
#[inline]
pub fn parse_action(line: &[u8]) -> Result<usize, AgentError> {
    let t = line.strip_suffix(b"\r").unwrap_or(line);
    if t.is_empty() || t.len() > 19 || !t.iter().all(u8::is_ascii_digit) {
        return Err(bad("an action (a non-negative integer)", line));
    }
    Ok(t.iter().fold(0usize, |n, d| n * 10 + (d - b'0') as usize))
}

/// The answer to `init`: `ready`, or `ready shm` to take the shared-memory transport for
/// this repetition (returns whether it did).
pub fn parse_ready(line: &[u8]) -> Result<bool, AgentError> {
    match line.strip_suffix(b"\r").unwrap_or(line) {
        b"ready" => Ok(false),
        b"ready shm" => Ok(true),
        _ => Err(bad("`ready` or `ready shm` (the answer to init)", line)),
    }
}

/// The answer to `close`: `none`, or `q` and `n` finite numbers.
pub fn parse_close(line: &[u8], n: usize) -> Result<Option<Vec<f64>>, AgentError> {
    let text = std::str::from_utf8(line).map_err(|_| bad("`q <numbers>` or `none`", line))?;
    let text = text.trim_end_matches('\r');
    if text == "none" {
        return Ok(None);
    }
    let Some(rest) = text.strip_prefix("q") else {
        return Err(bad("`q <numbers>` or `none` (the answer to close)", line));
    };
    let mut q = Vec::with_capacity(n);
    for tok in rest.split_ascii_whitespace() {
        match tok.parse::<f64>() {
            Ok(x) if x.is_finite() => q.push(x),
            _ => {
                return Err(AgentError {
                    message: format!("the Q-table holds `{tok}`; expected finite numbers"),
                    line: Some(excerpt(line)),
                });
            }
        }
    }
    Ok(Some(q))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_plain_tokens_and_numbers_round_trip() {
        let mut b = Vec::new();
        let i = AgentInit {
            n_states: 70,
            n_actions: 4,
            seed: 18446744073709551615,
            repetition: 3,
            gamma: Some(0.9),
        };
        init(&mut b, &i, r#"{"epsilon":0.1}"#);
        start(&mut b, 30);
        step(&mut b, -1.0, 31);
        step(&mut b, 0.1 + 0.2, 2);
        end(&mut b, 35.0, 37, true);
        end(&mut b, -1e-300, 5, false);
        close(&mut b);
        assert_eq!(
            String::from_utf8(b).unwrap(),
            "init 1 70 4 18446744073709551615 3 0.9 {\"epsilon\":0.1}\nstart 30\nstep -1 31\n\
             step 0.30000000000000004 2\nend 35 37 terminal\nend -1e-300 5 truncated\nclose\n"
        );
        for x in [
            0.1 + 0.2,
            -1e-300,
            1.0 / 3.0,
            f64::MAX,
            f64::MIN_POSITIVE,
            -0.0,
        ] {
            assert_eq!(
                format!("{x}").parse::<f64>().unwrap().to_bits(),
                x.to_bits()
            );
        }
    }

    #[test]
    fn answers_are_parsed_strictly() {
        assert_eq!(parse_action(b"3").unwrap(), 3);
        assert_eq!(parse_action(b"3\r").unwrap(), 3);
        for bad in [
            &b""[..],
            b"-1",
            b"3.0",
            b" 3",
            b"up",
            b"99999999999999999999",
        ] {
            assert!(parse_action(bad).is_err(), "{bad:?}");
        }
        let e = parse_action(b"error division by zero").unwrap_err();
        assert!(e.message.contains("division by zero"), "{e:?}");
        assert!(!parse_ready(b"ready").unwrap());
        assert!(parse_ready(b"ready shm\r").unwrap());
        assert!(parse_ready(b"ready pipe").is_err());
        assert!(parse_ready(b"3").is_err());
        assert_eq!(parse_close(b"none", 2).unwrap(), None);
        assert_eq!(
            parse_close(b"q 0.30000000000000004 -1", 2).unwrap(),
            Some(vec![0.1 + 0.2, -1.0])
        );
        assert!(parse_close(b"q 1 nan", 2).is_err());
        assert!(parse_close(b"0 1", 2).is_err());
    }
}
