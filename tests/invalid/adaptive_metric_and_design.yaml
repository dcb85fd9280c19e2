# expect: unknown metric `auc_men` (did you mean `auc_mean`?)
# expect: experiments[1].adaptive: an adaptive experiment compares learning configurations, and this one has 1; expected at least 2
# expect: experiments[2].adaptive.metric: `return_mean` needs an episode budget
# expect: experiments[3].adaptive: an experiment cannot both decide its repetitions by the evidence
# errors: 4
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  algorithm: {kind: q_learning, learning_rate: 0.5}
  policy: {kind: epsilon_greedy, epsilon: 0.1}
  timesteps: 500
experiments:
  - id: a
    adaptive: {min: 2, max: 5, batch: 1, metric: auc_men}
    grid: {policy.epsilon: [0.1, 0.2]}
  - id: b
    adaptive: {min: 2, max: 5, batch: 1}
  - id: c
    adaptive: {min: 2, max: 5, batch: 1, metric: return_mean}
    grid: {policy.epsilon: [0.1, 0.2]}
  - id: d
    adaptive: {min: 2, max: 5, batch: 1}
    evaluate: {select_by: final_mean, repetitions: 3}
    grid: {policy.epsilon: [0.1, 0.2]}
