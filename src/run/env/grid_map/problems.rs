//! The semantic check of a `grid_map`'s parameters: the map's shape and characters, one
//! start and at least one goal, rewards and probabilities in range, and changes that
//! move walls only, in increasing steps; each problem located by its path in the
//! environment and its row and column in the map.

use super::{GridMapParams, MAX_SCALE};

impl GridMapParams {
    /// Semantic problems: `(path relative to the environment, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out: Vec<(String, String)> = Vec::new();
        if self.rows.is_empty() || self.rows[0].is_empty() {
            out.push((
                "rows".into(),
                "the map is empty: needs at least one row and one column".into(),
            ));
            return out;
        }
        let w0 = self.rows[0].chars().count();
        if !(1..=MAX_SCALE).contains(&self.scale) {
            out.push((
                "scale".into(),
                format!("must be in 1..={MAX_SCALE}, found {}", self.scale),
            ));
            return out;
        }
        let k = self.scale;
        if let Some(m) = crate::run::env::too_many_states(w0 * k, self.rows.len() * k) {
            out.push(("rows".into(), m));
            return out;
        }
        let mut starts = Vec::new();
        let mut goals = 0;
        for (r, row) in self.rows.iter().enumerate() {
            let len = row.chars().count();
            if len != w0 {
                out.push((
                    format!("rows[{r}]"),
                    format!("ragged map: row {r} has {len} characters, row 0 has {w0}"),
                ));
            }
            for (c, ch) in row.chars().enumerate() {
                match ch {
                    'S' => starts.push((r, c)),
                    'G' => goals += 1,
                    '1'..='9' => {
                        goals += 1;
                        let k = ch as usize - '1' as usize;
                        if k >= self.goal_rewards.len() {
                            out.push((
                                format!("rows[{r}]"),
                                format!(
                                    "goal '{ch}' at row {r}, column {c} has no reward: goal_rewards has {} entries, needs at least {}",
                                    self.goal_rewards.len(),
                                    k + 1
                                ),
                            ));
                        }
                    }
                    '.' | '#' | 'C' => {}
                    _ => out.push((
                        format!("rows[{r}]"),
                        format!("unknown character '{ch}' at row {r}, column {c} (expected one of S G # C . 1-9)"),
                    )),
                }
            }
        }
        match starts.len() {
            0 => out.push(("rows".into(), "no start cell 'S'".into())),
            1 => {}
            n => out.push((
                "rows".into(),
                format!(
                    "{n} start cells 'S', expected one: at {}",
                    starts
                        .iter()
                        .map(|(r, c)| format!("row {r} column {c}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
        }
        if goals == 0 {
            out.push(("rows".into(), "no goal cell ('G' or a digit 1-9)".into()));
        }
        if !(0.0..=1.0).contains(&self.slip_probability) {
            out.push((
                "slip_probability".into(),
                format!(
                    "must be a probability in [0, 1], found {}",
                    self.slip_probability
                ),
            ));
        }
        for (name, v) in [
            ("goal_reward", self.goal_reward),
            ("step_reward", self.step_reward),
            ("cliff_reward", self.cliff_reward),
        ] {
            if !v.is_finite() {
                out.push((name.into(), format!("must be finite, found {v}")));
            }
        }
        for (i, v) in self.goal_rewards.iter().enumerate() {
            if !v.is_finite() {
                out.push((
                    format!("goal_rewards[{i}]"),
                    format!("must be finite, found {v}"),
                ));
            }
        }
        self.change_problems(&mut out);
        out
    }

    /// Problems of `changes`: sizes, characters that may differ, increasing steps.
    fn change_problems(&self, out: &mut Vec<(String, String)>) {
        let mut prev = 0u64;
        for (i, ch) in self.changes.iter().enumerate() {
            let at = format!("changes[{i}]");
            if ch.at_step <= prev {
                out.push((
                    format!("{at}.at_step"),
                    if i == 0 {
                        format!("must be at least 1, found {}", ch.at_step)
                    } else {
                        format!(
                            "changes must come in increasing at_step: found {} after {prev}",
                            ch.at_step
                        )
                    },
                ));
            }
            prev = prev.max(ch.at_step);
            if ch.rows.len() != self.rows.len() {
                out.push((
                    format!("{at}.rows"),
                    format!(
                        "a changed map must have the size of `rows`: found {} rows, expected {}",
                        ch.rows.len(),
                        self.rows.len()
                    ),
                ));
                continue;
            }
            for (r, (new, old)) in ch.rows.iter().zip(&self.rows).enumerate() {
                let (n, o) = (new.chars().count(), old.chars().count());
                if n != o {
                    out.push((
                        format!("{at}.rows[{r}]"),
                        format!("row {r} has {n} characters, expected {o} as in `rows`"),
                    ));
                    continue;
                }
                let wall_or_plain = |c: char| c == '#' || c == '.';
                for (c, (x, y)) in new.chars().zip(old.chars()).enumerate() {
                    if x != y && !(wall_or_plain(x) && wall_or_plain(y)) {
                        out.push((
                            format!("{at}.rows[{r}]"),
                            format!(
                                "'{x}' at row {r}, column {c} where `rows` has '{y}': a change may move walls ('#' and '.') only"
                            ),
                        ));
                        break;
                    }
                }
            }
        }
    }
}
