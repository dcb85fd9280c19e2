//! The check of the windy gridworld's parameters: each problem at its path, with what was
//! expected and what was found.

use super::WindyParams;

impl WindyParams {
    /// Semantic problems: `(path relative to the environment, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        let mut push = |p: &str, m: String| out.push((p.to_string(), m));
        if self.width == 0 {
            push("width", "must be at least 1, found 0".into());
        }
        if self.height == 0 {
            push("height", "must be at least 1, found 0".into());
        }
        if let Some(m) = crate::run::env::too_many_states(self.width, self.height) {
            push("width", m);
            return out;
        }
        if self.wind.len() != self.width {
            push(
                "wind",
                format!(
                    "needs one entry per column: expected {} (the width), found {}",
                    self.width,
                    self.wind.len()
                ),
            );
        }
        let inside = |c: [usize; 2]| c[0] < self.width && c[1] < self.height;
        if !inside(self.start) {
            push(
                "start",
                format!(
                    "[{}, {}] is outside the {}x{} grid (x must be < {}, y < {})",
                    self.start[0], self.start[1], self.width, self.height, self.width, self.height
                ),
            );
        }
        if self.goals.is_empty() {
            push("goals", "at least one goal is needed".into());
        }
        for (i, g) in self.goals.iter().enumerate() {
            if !inside(g.at) {
                push(
                    &format!("goals[{i}].at"),
                    format!(
                        "[{}, {}] is outside the {}x{} grid (x must be < {}, y < {})",
                        g.at[0], g.at[1], self.width, self.height, self.width, self.height
                    ),
                );
            }
            if g.at == self.start {
                push(
                    &format!("goals[{i}].at"),
                    format!("[{}, {}] is the start cell", g.at[0], g.at[1]),
                );
            }
            if let Some(j) = self.goals[..i].iter().position(|h| h.at == g.at) {
                push(
                    &format!("goals[{i}].at"),
                    format!("[{}, {}] is already goals[{j}]", g.at[0], g.at[1]),
                );
            }
            if !g.reward.is_finite() {
                push(
                    &format!("goals[{i}].reward"),
                    format!("must be finite, found {}", g.reward),
                );
            }
        }
        if !(0.0..=1.0).contains(&self.wind_probability) {
            push(
                "wind_probability",
                format!(
                    "must be a probability in [0, 1], found {}",
                    self.wind_probability
                ),
            );
        }
        if !self.step_reward.is_finite() {
            push(
                "step_reward",
                format!("must be finite, found {}", self.step_reward),
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::super::Goal;
    use super::*;

    #[test]
    fn problems_are_reported_with_paths() {
        let p = WindyParams {
            width: 3,
            goals: vec![
                Goal {
                    at: [1, 1],
                    reward: 1.0,
                },
                Goal {
                    at: [5, 1],
                    reward: 1.0,
                },
            ],
            start: [1, 1],
            wind_probability: 1.5,
            ..WindyParams::default()
        };
        let probs = p.problems();
        let paths: Vec<&str> = probs.iter().map(|(p, _)| p.as_str()).collect();
        assert!(paths.contains(&"wind"), "{probs:?}");
        assert!(
            probs
                .iter()
                .any(|(p, m)| p == "wind" && m.contains("expected 3") && m.contains("found 10"))
        );
        assert!(paths.contains(&"goals[1].at"));
        assert!(paths.contains(&"goals[0].at")); // the start
        assert!(paths.contains(&"wind_probability"));
        assert!(WindyParams::default().problems().is_empty());
        let none = WindyParams {
            goals: vec![],
            ..WindyParams::default()
        };
        assert_eq!(none.problems()[0].0, "goals");
    }
}
