//! The agent x check table of results that grade agents (`Results::grading`): for each
//! agent and per-agent check the value read, the threshold, the points, those earned and
//! the outcome; each agent's total. The grade files (`report::grades`) are written from it.

use crate::analysis::checks::CheckResult;
use crate::suite::model::Visibility;
use serde::{Deserialize, Serialize};

/// How a check went.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Passed,
    #[default]
    Failed,
    /// The agent (or another configuration the check reads) failed: no metric to check.
    AgentFailed,
    /// Not evaluated (see [`CheckResult::skipped`]).
    Skipped,
}

impl Outcome {
    pub fn as_str(&self) -> &'static str {
        match self {
            Outcome::Passed => "passed",
            Outcome::Failed => "failed",
            Outcome::AgentFailed => "agent_failed",
            Outcome::Skipped => "skipped",
        }
    }
}

/// One cell of the agent x check table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    pub outcome: Outcome,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
    /// The check's points, and those this agent earned.
    pub points: f64,
    pub earned: f64,
}

/// The agent x check table of a suite that grades agents.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grading {
    /// The agents, in the order they first appear.
    pub agents: Vec<String>,
    /// The per-agent checks' names, in suite order.
    pub checks: Vec<String>,
    /// Each check's points and visibility, in the order of `checks`.
    #[serde(default)]
    pub points: Vec<f64>,
    #[serde(default)]
    pub visibility: Vec<Visibility>,
    /// `cells[agent][check]`: `None` when that check is not about that agent (results
    /// of earlier versions, with a boolean per cell, read as one-point cells).
    #[serde(deserialize_with = "cells_or_booleans")]
    pub cells: Vec<Vec<Option<Cell>>>,
    /// How many per-agent checks each agent passed.
    pub passed: Vec<usize>,
    /// Each agent's points, and the most an agent could earn (the sum of the checks').
    #[serde(default)]
    pub earned: Vec<f64>,
    #[serde(default)]
    pub max_points: f64,
}

fn cells_or_booleans<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Vec<Vec<Option<Cell>>>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Either {
        Cell(Cell),
        Passed(bool),
    }
    let rows: Vec<Vec<Option<Either>>> = Deserialize::deserialize(d)?;
    Ok(rows
        .into_iter()
        .map(|row| {
            row.into_iter()
                .map(|c| {
                    c.map(|c| match c {
                        Either::Cell(c) => c,
                        Either::Passed(p) => Cell {
                            outcome: if p { Outcome::Passed } else { Outcome::Failed },
                            value: None,
                            threshold: None,
                            points: 1.0,
                            earned: if p { 1.0 } else { 0.0 },
                        },
                    })
                })
                .collect()
        })
        .collect())
}

/// The grading table of per-agent check results (`None` without any). Check names are
/// unique in a suite (validated), so a cell holds one result.
pub fn grading(results: &[CheckResult]) -> Option<Grading> {
    let mut agents: Vec<String> = Vec::new();
    let mut checks: Vec<String> = Vec::new();
    let mut points: Vec<f64> = Vec::new();
    let mut visibility: Vec<Visibility> = Vec::new();
    for r in results {
        if let Some(a) = &r.agent {
            if !agents.contains(a) {
                agents.push(a.clone());
            }
            if !checks.contains(&r.name) {
                checks.push(r.name.clone());
                points.push(r.points);
                visibility.push(r.visibility);
            }
        }
    }
    if agents.is_empty() {
        return None;
    }
    let mut cells: Vec<Vec<Option<Cell>>> = vec![vec![None; checks.len()]; agents.len()];
    for r in results {
        if let Some(a) = &r.agent {
            let i = agents.iter().position(|x| x == a).unwrap_or(0);
            let j = checks.iter().position(|x| *x == r.name).unwrap_or(0);
            if cells[i][j].is_none() {
                cells[i][j] = Some(Cell {
                    outcome: r.outcome,
                    value: r.value,
                    threshold: r.threshold,
                    points: r.points,
                    earned: r.earned,
                });
            }
        }
    }
    let passed = cells
        .iter()
        .map(|row| {
            row.iter()
                .filter(|c| c.as_ref().is_some_and(|c| c.outcome == Outcome::Passed))
                .count()
        })
        .collect();
    let earned = cells
        .iter()
        .map(|row| row.iter().flatten().map(|c| c.earned).sum())
        .collect();
    let max_points = points.iter().sum();
    Some(Grading {
        agents,
        checks,
        points,
        visibility,
        cells,
        passed,
        earned,
        max_points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grading_cells_of_earlier_results_read_as_one_point_each() {
        let old = serde_json::json!({
            "agents": ["a.py", "b.py"],
            "checks": ["learns"],
            "cells": [[true], [false]],
            "passed": [1, 0],
        });
        let g: Grading = serde_json::from_value(old).unwrap();
        let c = |i: usize| g.cells[i][0].as_ref().unwrap();
        assert_eq!((c(0).outcome, c(0).earned), (Outcome::Passed, 1.0));
        assert_eq!((c(1).outcome, c(1).earned), (Outcome::Failed, 0.0));
        let back: Grading = serde_json::from_value(serde_json::to_value(&g).unwrap()).unwrap();
        assert_eq!(back, g);
    }
}
