# expect: environments.m.states[1].actions: non-terminal state `B` needs at least one action (or `terminal: true`)
# expect: environments.m.start: no state `C`
# expect: environments.m.states[0].actions[0].outcomes[0].reward.normal.sd: must be a finite number >= 0, found -1
name: broken
seed: 1
environments:
  m:
    kind: tabular_mdp
    states:
      - name: A
        actions:
          - { name: go, outcomes: [{ next: B, reward: { normal: { mean: 0, sd: -1 } } }] }  #!
      - name: B
    start: C
defaults:
  environment: m
  timesteps: 1000
experiments:
  - id: a
    algorithm: {kind: q_learning}
    policy: {kind: greedy}
