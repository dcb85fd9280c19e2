# expect: experiments[0].figures[0].sensitivity: `policy.epsilon` is not a numeric parameter of this experiment; swept parameters: algorithm.learning_rate
# expect: checks[0].significance: expected a level in (0, 0.5], found 0.9
# expect: checks[1].significance: `final_ci95_low` has no per-repetition values to test
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  timesteps: 1000
  repetitions: 2
experiments:
  - id: a
    algorithm: {kind: q_learning}
    policy: {kind: greedy}
    grid: {algorithm.learning_rate: [0.1, 0.2]}
    figures:
      - sensitivity: policy.epsilon  #!
checks:
  - name: "a level out of range"
    experiment: a
    config: {algorithm.learning_rate: 0.1}
    metric: final_mean
    beats: {algorithm.learning_rate: 0.2}
    significance: 0.9
  - name: "an interval bound cannot be tested"
    experiment: a
    config: {algorithm.learning_rate: 0.1}
    metric: final_ci95_low
    above: 0
    significance: 0.05
