//! Gymnasium's Blackjack (`Blackjack-v1`; matched against gymnasium 1.4.0,
//! `gymnasium/envs/toy_text/blackjack.py`), Sutton & Barto (2018) Example 5.1, with an
//! exact model: the deck is infinite, so every card is 1-9 with probability 1/13 and 10
//! with 4/13, independently.
//!
//! Actions STICK 0, HIT 1. States: Gymnasium's observation `(player sum, dealer card,
//! usable ace)` flattened as `numpy.ravel_multi_index(obs, (32, 11, 2))`, that is
//! `player * 22 + dealer * 2 + ace` (0-703, the layout of a `(32, 11, 2, 2)` Q-table
//! reshaped to 704 rows), then 704 + `dealer - 1` (704-713): the opening hand A + 10
//! (a natural) facing `dealer`, which Gymnasium observes as `(21, dealer, 1)` but which
//! scores differently under `sab` and `natural`; and 714, the end of a game after STICK.
//! The playable states are player sums 4-21 without a usable ace and 12-21 with one,
//! dealer cards 1-10 (ace 1), and the naturals; every other state is terminal: a bust
//! (HIT past 21) ends in its observation `(sum, dealer, 0)`, sums 22-31, with reward -1;
//! the rest are never reached. STICK plays the dealer out (drawing below 17, standing on
//! soft 17) and ends in 714 with reward `cmp(player, dealer)`; under `sab` a natural
//! wins 1 unless the dealer has one too (0); with `natural` and not `sab` a natural that
//! wins gets 1.5. HIT is the next card, reward 0 unless it busts.
//!
//! The model's outcome probabilities are products and sums of card probabilities
//! computed in a fixed order. Sampling draws from the model: one `uniform()` per step
//! with more than one outcome (every HIT and STICK), one `uniform()` at a reset (the
//! start distribution of the two player cards and the dealer's card). An episode is at
//! most 21 steps (every HIT adds at least 1 to a sum that busts past 21), so the default
//! episode cap, 21, never truncates; Gymnasium registers none.

use crate::run::env::panels::{Panel, PanelAction, Panels};
use crate::run::env::table_env::TableEnv;
use crate::run::env::tables::Tables;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The first natural state (A + 10 facing dealer card 1).
pub const NATURAL: usize = 704;
/// The end of a game after STICK.
pub const OVER: usize = 714;
/// The number of states.
pub const N_STATES: usize = 715;
/// An episode's longest length (the default episode cap, never reached).
pub const MAX_STEPS: u64 = 21;

/// Parameters of blackjack (Gymnasium's `BlackjackEnv` arguments; the defaults are
/// `Blackjack-v1`'s registration, `sab: true`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BlackjackParams {
    /// Sutton & Barto's rules: a natural wins 1 unless the dealer has one (overrides `natural`).
    #[serde(default = "yes")]
    pub sab: bool,
    /// Without `sab`: a winning natural pays 1.5.
    #[serde(default)]
    pub natural: bool,
}

fn yes() -> bool {
    true
}

impl Default for BlackjackParams {
    fn default() -> Self {
        BlackjackParams {
            sab: true,
            natural: false,
        }
    }
}

impl BlackjackParams {
    /// Semantic problems (none: every setting is valid).
    pub fn problems(&self) -> Vec<(String, String)> {
        Vec::new()
    }
}

/// The probability of drawing a card of value `c` (1-10).
fn card(c: usize) -> f64 {
    if c == 10 { 4.0 / 13.0 } else { 1.0 / 13.0 }
}

/// The state of observation `(player, dealer, ace)`.
pub fn state(player: usize, dealer: usize, ace: usize) -> usize {
    player * 22 + dealer * 2 + ace
}

/// The observation `(player, dealer, ace)` of a state below [`NATURAL`]; a natural
/// state's is `(21, dealer, 1)`.
pub fn observation(s: usize) -> (usize, usize, usize) {
    if (NATURAL..OVER).contains(&s) {
        return (21, s - NATURAL + 1, 1);
    }
    (s / 22, s / 2 % 11, s % 2)
}

/// Whether `(player, dealer, ace)` is a state where the player acts.
fn playable(player: usize, dealer: usize, ace: usize) -> bool {
    (1..=10).contains(&dealer)
        && match ace {
            0 => (4..=21).contains(&player),
            _ => (12..=21).contains(&player),
        }
}

/// The dealer's final sum (17-21, or 22 for a bust) from a hand of raw sum `raw` (aces
/// as 1) with or without an ace: `[p(17), p(18), p(19), p(20), p(21), p(bust)]`.
fn dealer_from(raw: usize, ace: bool, memo: &mut [[Option<[f64; 6]>; 2]; 27]) -> [f64; 6] {
    if let Some(d) = memo[raw][ace as usize] {
        return d;
    }
    let sum = if ace && raw + 10 <= 21 { raw + 10 } else { raw };
    let mut out = [0.0; 6];
    if sum >= 17 {
        out[sum.min(22) - 17] = 1.0;
    } else {
        for c in 1..=10 {
            let d = dealer_from(raw + c, ace || c == 1, memo);
            for k in 0..6 {
                out[k] += card(c) * d[k];
            }
        }
    }
    memo[raw][ace as usize] = Some(out);
    out
}

/// The built environment.
#[derive(Clone, Debug)]
pub struct Blackjack {
    tables: Tables,
}

impl Blackjack {
    /// Build from parameters.
    pub fn new(p: &BlackjackParams) -> Self {
        let mut memo = [[None; 2]; 27];
        // Per dealer card: the final sums without and with a dealer natural.
        let mut dealer = [([0.0; 6], 0.0); 11];
        for (d, slot) in dealer.iter_mut().enumerate().skip(1) {
            let mut dist = [0.0; 6];
            let mut nat = 0.0;
            for h in 1..=10 {
                let f = dealer_from(d + h, d == 1 || h == 1, &mut memo);
                let is_nat = (d == 1 && h == 10) || (d == 10 && h == 1);
                if is_nat {
                    nat += card(h);
                } else {
                    for k in 0..6 {
                        dist[k] += card(h) * f[k];
                    }
                }
            }
            *slot = (dist, nat);
        }
        let terminal: Vec<bool> = (0..N_STATES)
            .map(|s| {
                if s >= OVER {
                    return true;
                }
                if s >= NATURAL {
                    return false;
                }
                let (pl, d, a) = observation(s);
                !playable(pl, d, a)
            })
            .collect();
        // Each start state's probability summed in the order of the loops (dealer card,
        // first card, second card), listed by state.
        let mut start_probs: Vec<Option<f64>> = vec![None; N_STATES];
        for d in 1..=10 {
            for c1 in 1..=10 {
                for c2 in 1..=10 {
                    let raw = c1 + c2;
                    let usable = (c1 == 1 || c2 == 1) && raw + 10 <= 21;
                    let s = if raw == 11 && usable {
                        NATURAL + d - 1
                    } else {
                        state(raw + 10 * usable as usize, d, usable as usize)
                    };
                    let pr = card(d) * card(c1) * card(c2);
                    let e = &mut start_probs[s];
                    *e = Some(e.map_or(pr, |p| p + pr));
                }
            }
        }
        let starts: Vec<(usize, f64)> = (0..N_STATES)
            .filter_map(|s| start_probs[s].map(|p| (s, p)))
            .collect();
        let tables = Tables::from_outcomes(2, terminal, &starts, |s, a, out| {
            let natural = s >= NATURAL;
            let (player, d, ace) = observation(s);
            if a == 1 {
                let raw = player - 10 * ace;
                for c in 1..=10 {
                    let r = raw + c;
                    let usable = (ace == 1 || c == 1) && r + 10 <= 21;
                    let sum = r + 10 * usable as usize;
                    if sum > 21 {
                        out.push((card(c), state(sum, d, 0), -1.0));
                    } else {
                        out.push((card(c), state(sum, d, usable as usize), 0.0));
                    }
                }
                return;
            }
            let (dist, dealer_nat) = dealer[d];
            for (k, &pk) in dist.iter().enumerate() {
                let dealer_score = if k == 5 { 0 } else { 17 + k };
                let mut reward = match player.cmp(&dealer_score) {
                    std::cmp::Ordering::Greater => 1.0,
                    std::cmp::Ordering::Equal => 0.0,
                    std::cmp::Ordering::Less => -1.0,
                };
                if natural && p.sab {
                    reward = 1.0;
                } else if natural && p.natural && reward == 1.0 {
                    reward = 1.5;
                }
                out.push((pk, OVER, reward));
            }
            // The dealer's natural: 21 in two cards, a draw for the player's 21 (a
            // natural under `sab` too), else a loss.
            out.push((dealer_nat, OVER, if player == 21 { 0.0 } else { -1.0 }));
        });
        Blackjack { tables }
    }
}

impl TableEnv for Blackjack {
    const ACTIONS: Option<usize> = Some(2);
    #[inline(always)]
    fn tables(&self) -> &Tables {
        &self.tables
    }
    fn panel_drawing(&self) -> Option<Panels> {
        Some(panels())
    }
}

/// The drawing, as Sutton & Barto's Figure 5.2: one panel without and one with a usable
/// ace, the dealer's card across (A, 2-10), the player's sum up (4-21 without a usable
/// ace, 12-21 with one); cell `(dealer - 1, sum - 4)`. The naturals (704-713) are not
/// drawn: STICK is their only sensible action, and they share their cell with the
/// usable-ace 21s.
pub fn panels() -> Panels {
    let panel = |title: &str, ace: usize, lo: usize| Panel {
        title: title.into(),
        cells: (lo..=21)
            .flat_map(|sum| (1..=10).map(move |d| ((d - 1, sum - 4), state(sum, d, ace))))
            .collect(),
        outlined: Vec::new(),
        filled: Vec::new(),
    };
    let letter = |name: &str, l: &str| PanelAction::Letter {
        name: name.into(),
        letter: l.into(),
    };
    Panels {
        width: 10,
        height: 18,
        x_labels: std::iter::once("A".to_string())
            .chain((2..=10).map(|d| d.to_string()))
            .collect(),
        y_labels: (4..=21).map(|s| s.to_string()).collect(),
        x_title: "dealer showing".into(),
        y_title: "player sum".into(),
        fences: Vec::new(),
        labels: Vec::new(),
        labels_mean: String::new(),
        actions: vec![letter("stick", "S"), letter("hit", "H")],
        outlined_means: String::new(),
        filled_means: String::new(),
        columns: 2,
        panels: vec![panel("no usable ace", 0, 4), panel("usable ace", 1, 12)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::env::Environment;

    #[test]
    fn the_drawing_holds_every_playable_observation_once() {
        let env = Blackjack::new(&BlackjackParams::default());
        let d = panels();
        let mut seen = vec![0; N_STATES];
        for p in &d.panels {
            for &((x, y), s) in &p.cells {
                let (player, dealer, _) = observation(s);
                assert_eq!((x, y), (dealer - 1, player - 4));
                assert_eq!(d.y_labels[y], player.to_string());
                seen[s] += 1;
            }
        }
        // Every state where the player acts, but the naturals, is drawn once.
        for (s, &n) in seen.iter().enumerate() {
            let want = !env.is_terminal(s) && !(NATURAL..OVER).contains(&s);
            assert_eq!(n, usize::from(want), "state {s}");
        }
        assert_eq!(d.panels[0].cells.len() + d.panels[1].cells.len(), 180 + 100);
    }

    #[test]
    fn numbering_and_probabilities() {
        let env = Blackjack::new(&BlackjackParams::default());
        assert_eq!(state(21, 10, 1), 21 * 22 + 21);
        assert_eq!(observation(state(13, 1, 1)), (13, 1, 1));
        assert_eq!(observation(NATURAL + 9), (21, 10, 1));
        let total: f64 = env.starts().iter().map(|e| e.1).sum();
        assert!((total - 1.0).abs() < 1e-12);
        // A natural facing a 5: probability 2 * (1/13) * (4/13) * (1/13).
        let nat = env.starts().iter().find(|e| e.0 == NATURAL + 4).unwrap().1;
        assert!((nat - 2.0 * 4.0 / 13f64.powi(3)).abs() < 1e-15);
        let m = env.model();
        for s in 0..N_STATES {
            for a in 0..2 {
                let p: f64 = m.outcomes(s, a).iter().map(|t| t.prob).sum();
                assert!((p - 1.0).abs() < 1e-12, "({s}, {a}) sums to {p}");
            }
        }
        // Hard 20 hitting: only an ace (1/13) avoids the bust.
        let bust: f64 = m
            .outcomes(state(20, 5, 0), 1)
            .iter()
            .filter(|t| t.reward == -1.0)
            .map(|t| t.prob)
            .sum();
        assert!((bust - 12.0 / 13.0).abs() < 1e-12);
        assert!(env.is_terminal(state(25, 5, 0)) && env.is_terminal(OVER));
        assert!(!env.is_terminal(state(12, 1, 1)) && env.is_terminal(state(5, 1, 1)));
    }
}
