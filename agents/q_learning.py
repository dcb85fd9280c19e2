"""Tabular Q-learning with epsilon-greedy exploration, as a student writes it."""

import random

from rlsuite_agent import Agent, argmax, run


class QLearningAgent(Agent):
    def __init__(self, n_states, n_actions, epsilon=0.1, learning_rate=0.1, gamma=1.0):
        super().__init__(n_states, n_actions)
        self.epsilon = epsilon
        self.learning_rate = learning_rate
        self.gamma = gamma
        self.Q = [[0.0] * n_actions for _ in range(n_states)]

    def select_action(self, state):
        if random.random() < self.epsilon:
            return random.randrange(self.n_actions)
        return argmax(self.Q[state])

    def update(self, state, action, reward, next_state, done):
        target = reward if done else reward + self.gamma * max(self.Q[next_state])
        self.Q[state][action] += self.learning_rate * (target - self.Q[state][action])


if __name__ == "__main__":
    run(QLearningAgent)
