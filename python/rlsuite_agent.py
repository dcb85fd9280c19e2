"""Write a tabular agent in Python and benchmark it with rlsuite.

Standard library only (numpy is seeded when your agent imports it). Subclass `Agent`,
implement `select_action` and `update`, and end your file with `run(MyAgent)`:

    from rlsuite_agent import Agent, run

    class QLearningAgent(Agent):
        def __init__(self, n_states, n_actions, epsilon=0.1, learning_rate=0.1, gamma=1.0):
            super().__init__(n_states, n_actions)
            ...
        def select_action(self, state): ...
        def update(self, state, action, reward, next_state, done): ...

    if __name__ == "__main__":
        run(QLearningAgent)

rlsuite owns the environment, the budget and the recording of rewards; your agent only
sees state indices, rewards and episode ends. `run` speaks the protocol of
docs/agent-protocol.md (version 1) on stdin/stdout: for every repetition it builds a
fresh agent with `AgentClass(n_states, n_actions, **params)` (the suite's
`algorithm.params`, plus `gamma` when the suite sets it) after seeding `random` (and
numpy, if imported) from the repetition's seed, so a deterministic agent gives
byte-identical results. Print diagnostics to stderr, never to stdout.

Set `on_policy = True` on your class for SARSA-like agents: the next action is then
chosen before the update and passed to it, `update(state, action, reward, next_state,
next_action, done)`. Otherwise `update(state, action, reward, next_state, done)` runs
first and the next action is chosen after it. `done` is True only when `next_state` is
terminal; at a truncated episode end (length cap or budget) `done` is False, so you
bootstrap as usual.
"""

import json
import random
import sys
import traceback

PROTOCOL_VERSION = 1


class Agent:
    """Base class of a tabular agent: override `select_action` and `update`."""

    #: True for agents whose update needs the next action (SARSA).
    on_policy = False

    def __init__(self, n_states, n_actions, **_params):
        self.n_states = n_states
        self.n_actions = n_actions

    def select_action(self, state):
        raise NotImplementedError("implement select_action(state)")

    def update(self, *args):
        raise NotImplementedError("implement update(...)")

    def start_episode(self, state):
        """Called at the first state of every episode (before select_action)."""

    def end_episode(self, state, terminal):
        """Called after the last update of every episode."""

    def q_table(self):
        """The Q-table to report at the end of a repetition (rows of states), or None.
        By default the attribute `Q` if there is one."""
        return getattr(self, "Q", None)


def argmax(values):
    """The index of the largest value, ties broken uniformly at random."""
    m = max(values)
    best = [i for i, v in enumerate(values) if v == m]
    return best[0] if len(best) == 1 else random.choice(best)


def _seed(seed):
    random.seed(seed)
    np = sys.modules.get("numpy")
    if np is not None:
        np.random.seed(seed % (2**32))


def _flatten(q):
    if hasattr(q, "tolist"):
        q = q.tolist()
    out = []
    for row in q:
        if isinstance(row, (list, tuple)) or hasattr(row, "tolist"):
            out.extend(row.tolist() if hasattr(row, "tolist") else row)
        else:
            out.append(row)
    return out


def run(agent_class, stdin=None, stdout=None):
    """Serve rlsuite on stdin/stdout until it closes stdin."""
    inp = stdin or sys.stdin.buffer
    out = stdout or sys.stdout.buffer
    write, flush = out.write, out.flush
    agent = None
    s = a = 0
    try:
        for line in inp:
            parts = line.split()
            tag = parts[0] if parts else b""
            if tag == b"step":
                r = float(parts[1])
                s2 = int(parts[2])
                if on_policy:
                    a2 = select(s2)
                    update(s, a, r, s2, a2, False)
                else:
                    update(s, a, r, s2, False)
                    a2 = select(s2)
                s, a = s2, a2
                write(b"%d\n" % a)
                flush()
            elif tag == b"start":
                s = int(parts[1])
                agent.start_episode(s)
                a = select(s)
                write(b"%d\n" % a)
                flush()
            elif tag == b"end":
                r = float(parts[1])
                s2 = int(parts[2])
                terminal = parts[3] == b"terminal"
                if on_policy:
                    a2 = None if terminal else select(s2)
                    update(s, a, r, s2, a2, terminal)
                else:
                    update(s, a, r, s2, terminal)
                agent.end_episode(s2, terminal)
            elif tag == b"init":
                version = int(parts[1])
                if version != PROTOCOL_VERSION:
                    raise ValueError(f"protocol version {version}, expected {PROTOCOL_VERSION}")
                n_states, n_actions, seed = int(parts[2]), int(parts[3]), int(parts[4])
                gamma = parts[6]
                params = json.loads(line.split(None, 7)[7]) if len(parts) > 7 else {}
                if gamma != b"-" and "gamma" not in params:
                    params["gamma"] = float(gamma)
                _seed(seed)
                agent = agent_class(n_states, n_actions, **params)
                on_policy = bool(getattr(agent, "on_policy", False))
                select, update = agent.select_action, agent.update
                write(b"ready\n")
                flush()
            elif tag == b"close":
                q = agent.q_table() if agent is not None else None
                if q is None:
                    write(b"none\n")
                else:
                    write(("q " + " ".join(repr(float(x)) for x in _flatten(q)) + "\n").encode())
                flush()
            else:
                raise ValueError(f"unknown message {line[:80]!r}")
    except BrokenPipeError:
        return
    except Exception as e:  # report, then exit non-zero: rlsuite shows both
        traceback.print_exc(file=sys.stderr)
        try:
            msg = f"{type(e).__name__}: {e}".replace("\n", " ")
            write(f"error {msg}\n".encode())
            flush()
        except OSError:
            pass
        sys.exit(1)
