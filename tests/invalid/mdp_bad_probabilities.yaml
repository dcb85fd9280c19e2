# expect: environments.chain.states[0].actions[0].outcomes: the probabilities of action `go` in state `A` sum to 0.9
# expect: environments.chain.states[0].actions[0].outcomes[1].next: no state `Z`; expected one of A, end
# expect: environments.chain.states[1].actions: terminal state `end` must not have actions
name: broken
seed: 1
environments:
  chain:
    kind: tabular_mdp
    states:
      - name: A
        actions:
          - name: go
            outcomes:  #!
              - { next: end, probability: 0.5 }
              - { next: Z, probability: 0.4 }
      - name: end
        terminal: true
        actions: [{ name: x, outcomes: [{ next: A }] }]
    start: A
defaults:
  environment: chain
  timesteps: 1000
experiments:
  - id: a
    algorithm: {kind: q_learning}
    policy: {kind: greedy}
