# expect: experiments[0].indicators[0].action: no action `up`; expected one of right, left (in state `A`)
# expect: experiments[0].figures[0].indicator: no indicator `left_from_b` in this experiment
name: broken
seed: 1
environments:
  m:
    kind: tabular_mdp
    states:
      - name: A
        actions:
          - { name: right, outcomes: [{ next: end }] }
          - { name: left, outcomes: [{ next: end, reward: 1 }] }
      - { name: end, terminal: true }
    start: A
defaults:
  environment: m
  timesteps: 1000
experiments:
  - id: a
    algorithm: {kind: q_learning, learning_rate: sample_average}
    policy: {kind: greedy}
    indicators:
      - { name: left_from_a, kind: action_taken, state: A, action: up }  #!
    figures:
      - { metric: indicator, indicator: left_from_b }
