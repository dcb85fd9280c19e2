# expect: experiments[0].evaluate.select_by: unknown metric `final_maen` (did you mean `final_mean`?); expected one of final_mean, final_median
# expect: experiments[0].evaluate.repetitions: expected at least 2 evaluation repetitions (an interval needs two), found 1
# expect: experiments[1].evaluate.select_by: `return_final_mean` needs an episode budget (`episodes: N`), but `Q-learning, ε-greedy, α = 0.1` has a timestep budget
# expect: experiments[2].evaluate: an evaluation stage selects among learning configurations, but every configuration of this experiment is a Q-value iteration
# expect: experiments[3].evaluate.select_by: `gap_to_optimum` cannot select a configuration
# absent: experiments[4]
# errors: 5
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  algorithm: {kind: q_learning}
  policy: {kind: epsilon_greedy, epsilon: 0.1}
  timesteps: 1000
  repetitions: 2
experiments:
  - id: a
    grid:
      algorithm.learning_rate: [0.1, 0.2]
    evaluate: {select_by: final_maen, repetitions: 1} #!
  - id: b
    grid:
      algorithm.learning_rate: [0.1, 0.2]
    evaluate: {select_by: return_final_mean, repetitions: 10}
  - id: c
    algorithm: {kind: q_value_iteration}
    evaluate: {select_by: final_mean, repetitions: 10}
  - id: d
    grid:
      algorithm.learning_rate: [0.1, 0.2]
    evaluate: {select_by: gap_to_optimum, repetitions: 10}
  - id: single
    evaluate: {select_by: final_mean, repetitions: 10}
