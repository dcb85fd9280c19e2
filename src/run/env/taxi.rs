//! Gymnasium's Taxi (`Taxi-v4`; matched against gymnasium 1.4.0,
//! `gymnasium/envs/toy_text/taxi.py`), Dietterich's taxi domain (2000), with Gymnasium's
//! numbering.
//!
//! The 5 x 5 map with its walls and the four depots R (0, 0), G (0, 4), Y (4, 0), B (4, 3)
//! as `(row, col)`. State `((taxi_row * 5 + taxi_col) * 5 + passenger) * 4 + destination`,
//! `passenger` a depot index 0-3 or 4 in the taxi, `destination` a depot index. Actions
//! SOUTH 0, NORTH 1, EAST 2, WEST 3, PICKUP 4, DROPOFF 5. Every step costs -1; a pickup
//! where the passenger is not, or a drop-off with no passenger or off the depots, costs
//! -10 and changes nothing; a drop-off at the destination gives +20 and ends the episode
//! (the states with `passenger == destination` are terminal: only that move enters them);
//! a drop-off at another depot leaves the passenger there (-1). Episodes start uniformly
//! on the 300 states with the passenger at a depot other than the destination. With
//! `is_rainy` a move that is possible goes forward with `rainy_probability` and to either
//! side with half the rest (Gymnasium's `P[s][a]` order: forward, left, right; a side move
//! into a wall stays). The default episode cap is Gymnasium's time limit, 200 steps.
//! `fickle_passenger` is not modelled: its destination change depends on a hidden flag
//! drawn at reset, so the 500 states are not Markov under it.
//!
//! Random numbers per step: one `uniform()` when `(s, a)` has more than one distinct
//! outcome (rainy only); one `uniform()` at a reset.

use crate::run::env::panels::{Panel, PanelAction, Panels};
use crate::run::env::table_env::TableEnv;
use crate::run::env::tables::Tables;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Gymnasium's map.
pub const MAP: [&str; 7] = [
    "+---------+",
    "|R: | : :G|",
    "| : | : : |",
    "| : : : : |",
    "| | : | : |",
    "|Y| : |B: |",
    "+---------+",
];
/// The depots R, G, Y, B as `(row, col)`.
pub const LOCS: [(usize, usize); 4] = [(0, 0), (0, 4), (4, 0), (4, 3)];
/// The number of states.
pub const N_STATES: usize = 500;

/// Parameters of taxi (Gymnasium's `TaxiEnv` arguments).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TaxiParams {
    /// Moves may slip sideways (Dietterich 2000, section 7.1).
    #[serde(default)]
    pub is_rainy: bool,
    /// With `is_rainy`, the probability that a possible move goes forward (Gymnasium's default 0.8).
    #[serde(default = "rainy")]
    pub rainy_probability: f64,
    /// Not supported (must be false): the fickle passenger is not Markov in the 500 states.
    #[serde(default)]
    pub fickle_passenger: bool,
}

fn rainy() -> f64 {
    0.8
}

impl Default for TaxiParams {
    fn default() -> Self {
        TaxiParams {
            is_rainy: false,
            rainy_probability: rainy(),
            fickle_passenger: false,
        }
    }
}

impl TaxiParams {
    /// Semantic problems: `(path relative to the environment, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        if !(0.0..=1.0).contains(&self.rainy_probability) {
            out.push((
                "rainy_probability".into(),
                format!(
                    "must be a probability in [0, 1], found {}",
                    self.rainy_probability
                ),
            ));
        }
        if self.fickle_passenger {
            out.push((
                "fickle_passenger".into(),
                "expected false, found true: Gymnasium's fickle passenger changes destination by a flag drawn at reset and not part of the state, so it has no exact model over the 500 states".into(),
            ));
        }
        out
    }
}

/// Gymnasium's `encode`.
pub fn encode(row: usize, col: usize, pass: usize, dest: usize) -> usize {
    ((row * 5 + col) * 5 + pass) * 4 + dest
}

/// Gymnasium's `decode`: `(row, col, passenger, destination)`.
pub fn decode(s: usize) -> (usize, usize, usize, usize) {
    (s / 100, s / 20 % 5, s / 4 % 5, s % 4)
}

fn desc(row: usize, i: usize) -> u8 {
    MAP[1 + row].as_bytes()[i]
}

/// The built environment.
#[derive(Clone, Debug)]
pub struct Taxi {
    tables: Tables,
}

/// The outcome of pickup (4) or dropoff (5): `(passenger, reward, terminated)`.
fn pick_or_drop(a: usize, row: usize, col: usize, pass: usize, dest: usize) -> (usize, f64) {
    let at = (row, col);
    if a == 4 {
        if pass < 4 && at == LOCS[pass] {
            (4, -1.0)
        } else {
            (pass, -10.0)
        }
    } else if at == LOCS[dest] && pass == 4 {
        (dest, 20.0)
    } else if pass == 4 && LOCS.contains(&at) {
        (LOCS.iter().position(|&l| l == at).unwrap_or(pass), -1.0)
    } else {
        (pass, -10.0)
    }
}

/// Gymnasium's `_calc_new_position`: a side move, stopped by walls.
fn side(row: usize, col: usize, (dr, dc): (i64, i64)) -> (usize, usize) {
    let nr = (row as i64 + dr).clamp(0, 4) as usize;
    let nc = (col as i64 + dc).clamp(0, 4) as usize;
    if dc == 1 && desc(nr, 2 * nc) != b':' {
        return (row, col);
    }
    if dc == -1 && desc(nr, 2 * nc + 2) != b':' {
        return (row, col);
    }
    (nr, nc)
}

impl Taxi {
    /// Build from parameters free of problems.
    pub fn new(p: &TaxiParams) -> Self {
        let terminal: Vec<bool> = (0..N_STATES)
            .map(|s| {
                let (_, _, pass, dest) = decode(s);
                pass == dest
            })
            .collect();
        let starts: Vec<(usize, f64)> = (0..N_STATES)
            .filter(|&s| {
                let (_, _, pass, dest) = decode(s);
                pass < 4 && pass != dest
            })
            .map(|s| (s, 1.0 / 300.0))
            .collect();
        let lateral = (1.0 - p.rainy_probability) / 2.0;
        let tables = Tables::from_outcomes(6, terminal, &starts, |s, a, out| {
            let (row, col, pass, dest) = decode(s);
            let can_move = match a {
                0 => row < 4,
                1 => row > 0,
                2 => desc(row, 2 * col + 2) == b':',
                3 => desc(row, 2 * col) == b':',
                _ => false,
            };
            if a >= 4 {
                let (np, r) = pick_or_drop(a, row, col, pass, dest);
                out.push((1.0, encode(row, col, np, dest), r));
                return;
            }
            // (forward, left, right) of each heading, as Gymnasium's rainy moves.
            const SIDES: [[(i64, i64); 3]; 4] = [
                [(1, 0), (0, 1), (0, -1)],
                [(-1, 0), (0, -1), (0, 1)],
                [(0, 1), (-1, 0), (1, 0)],
                [(0, -1), (1, 0), (-1, 0)],
            ];
            let (mut fr, mut fc, mut left, mut right) = (row, col, (row, col), (row, col));
            if can_move {
                let (dr, dc) = SIDES[a][0];
                fr = (row as i64 + dr).clamp(0, 4) as usize;
                fc = (col as i64 + dc).clamp(0, 4) as usize;
                left = side(row, col, SIDES[a][1]);
                right = side(row, col, SIDES[a][2]);
            }
            if p.is_rainy {
                out.push((p.rainy_probability, encode(fr, fc, pass, dest), -1.0));
                out.push((lateral, encode(left.0, left.1, pass, dest), -1.0));
                out.push((lateral, encode(right.0, right.1, pass, dest), -1.0));
            } else {
                out.push((1.0, encode(fr, fc, pass, dest), -1.0));
            }
        });
        Taxi { tables }
    }
}

impl TableEnv for Taxi {
    const ACTIONS: Option<usize> = Some(6);
    #[inline(always)]
    fn tables(&self) -> &Tables {
        &self.tables
    }
    fn panel_drawing(&self) -> Option<Panels> {
        Some(panels())
    }
}

/// The depots' names, in index order.
pub const DEPOTS: [&str; 4] = ["R", "G", "Y", "B"];

/// The drawing: the 5 x 5 map with its walls and depots, one panel per destination
/// (rows of the figure) and passenger location (the other three depots, then in the
/// taxi), each cell the state of the taxi there. The 100 terminal states (passenger at
/// the destination) are not drawn. Cell `(x, y)` is `(col, 4 - row)`.
pub fn panels() -> Panels {
    let cell = |(row, col): (usize, usize)| (col, 4 - row);
    let mut fences = Vec::new();
    for row in 0..5 {
        for col in 0..4 {
            if desc(row, 2 * col + 2) == b'|' {
                fences.push([cell((row, col)), cell((row, col + 1))]);
            }
        }
    }
    let mut out = Vec::new();
    for dest in 0..4 {
        for pass in (0..5).filter(|&p| p != dest) {
            let title = match pass {
                4 => format!("in the taxi, to {}", DEPOTS[dest]),
                _ => format!("at {}, to {}", DEPOTS[pass], DEPOTS[dest]),
            };
            let cells = (0..5)
                .flat_map(|row| (0..5).map(move |col| (row, col)))
                .map(|(row, col)| (cell((row, col)), encode(row, col, pass, dest)))
                .collect();
            out.push(Panel {
                title,
                cells,
                outlined: LOCS.get(pass).map(|&l| cell(l)).into_iter().collect(),
                filled: vec![cell(LOCS[dest])],
            });
        }
    }
    let arrow = |name: &str, dx, dy| PanelAction::Arrow {
        name: name.into(),
        dx,
        dy,
    };
    let letter = |name: &str, l: &str| PanelAction::Letter {
        name: name.into(),
        letter: l.into(),
    };
    Panels {
        width: 5,
        height: 5,
        x_labels: (0..5).map(|c| c.to_string()).collect(),
        y_labels: (0..5).rev().map(|r| r.to_string()).collect(),
        x_title: String::new(),
        y_title: String::new(),
        fences,
        labels: LOCS
            .iter()
            .zip(DEPOTS)
            .map(|(&l, n)| (cell(l), n.to_string()))
            .collect(),
        labels_mean: "R, G, Y, B: the depots".into(),
        actions: vec![
            arrow("south", 0, -1),
            arrow("north", 0, 1),
            arrow("east", 1, 0),
            arrow("west", -1, 0),
            letter("pickup", "P"),
            letter("drop-off", "D"),
        ],
        outlined_means: "where the passenger waits".into(),
        filled_means: "the destination".into(),
        columns: 4,
        panels: out,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::env::Environment;
    use crate::run::rng::RunRng;

    #[test]
    fn encoding_walls_and_rewards_by_hand() {
        for s in 0..N_STATES {
            let (r, c, p, d) = decode(s);
            assert_eq!(encode(r, c, p, d), s);
        }
        let env = Taxi::new(&TaxiParams::default());
        let mut rng = RunRng::seed_from_u64(0);
        // Taxi at (0, 1), passenger at R, destination G: EAST is blocked by the wall.
        let s = encode(0, 1, 0, 1);
        assert_eq!(env.step(s, 2, &mut rng).next, s);
        assert_eq!(env.step(s, 3, &mut rng).next, encode(0, 0, 0, 1));
        // Pickup at R, then a drop-off at G ends with +20.
        let st = env.step(encode(0, 0, 0, 1), 4, &mut rng);
        assert_eq!((st.next, st.reward), (encode(0, 0, 4, 1), -1.0));
        let st = env.step(encode(0, 4, 4, 1), 5, &mut rng);
        assert_eq!(
            (st.next, st.reward, st.terminal),
            (encode(0, 4, 1, 1), 20.0, true)
        );
        // An illegal pickup costs -10.
        assert_eq!(env.step(encode(2, 2, 0, 1), 4, &mut rng).reward, -10.0);
        assert_eq!(env.starts().len(), 300);
        // The drawing: every non-terminal state once, in the cell of its taxi, and a
        // fence wherever the map has a wall between two cells.
        let d = panels();
        let mut seen = vec![0; N_STATES];
        for p in &d.panels {
            for &((x, y), s) in &p.cells {
                let (row, col, pass, dest) = decode(s);
                assert_eq!((x, y), (col, 4 - row));
                assert_ne!(pass, dest);
                seen[s] += 1;
            }
        }
        assert!((0..N_STATES).all(|s| seen[s] == usize::from(!env.is_terminal(s))));
        assert_eq!(d.panels.len(), 16);
        let fences: Vec<_> = d.fences.iter().map(|f| (f[0], f[1])).collect();
        // `|R: | : :G|`: a wall east of (0, 1); `|Y| : |B: |`: east of (4, 0) and (4, 2).
        assert_eq!(fences.len(), 6);
        assert!(fences.contains(&((1, 4), (2, 4))));
        assert!(fences.contains(&((0, 0), (1, 0))) && fences.contains(&((2, 0), (3, 0))));
        // A fence is exactly where EAST is blocked inside the map.
        for row in 0..5 {
            for col in 0..4 {
                let s = encode(row, col, 0, 1);
                let blocked = env.step(s, 2, &mut rng).next == s;
                assert_eq!(
                    blocked,
                    fences.contains(&((col, 4 - row), (col + 1, 4 - row)))
                );
            }
        }
        assert!(
            TaxiParams {
                fickle_passenger: true,
                ..TaxiParams::default()
            }
            .problems()
            .iter()
            .any(|(p, _)| p == "fickle_passenger")
        );
    }
}
