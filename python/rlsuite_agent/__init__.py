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
docs/agent-protocol.md (version 1) on stdin/stdout (and, where rlsuite offers it, its
shared-memory transport for the per-step messages): for every repetition it builds a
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
import mmap
import math
import os
import platform
import random
import select
import struct
import sys
import time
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
    """The index of the largest value, ties broken uniformly at random.

    Raises ValueError on a NaN or an infinite value (a diverged update), naming it:
    "Q[12] holds NaN: the update diverged".
    """
    values = list(values)
    if not values:
        raise ValueError("argmax of no values: the state has no actions")
    for i, v in enumerate(values):
        if not math.isfinite(v):
            what = "NaN" if v != v else ("inf" if v > 0 else "-inf")
            raise ValueError(f"Q[{i}] holds {what}: the update diverged")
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


class _Session:
    """The protocol's state between messages: the current agent and its last state and
    action. `handle` answers one message line (bytes) with the answer's bytes, or None."""

    def __init__(self, agent_class):
        self.agent_class = agent_class
        self.agent = None
        self.s = self.a = 0

    def handle(self, line):
        parts = line.split()
        tag = parts[0] if parts else b""
        if tag == b"step":
            r = float(parts[1])
            s2 = int(parts[2])
            if self.on_policy:
                a2 = self.select(s2)
                self.update(self.s, self.a, r, s2, a2, False)
            else:
                self.update(self.s, self.a, r, s2, False)
                a2 = self.select(s2)
            self.s, self.a = s2, a2
            return b"%d\n" % a2
        if tag == b"start":
            s = self.s = int(parts[1])
            self.agent.start_episode(s)
            self.a = self.select(s)
            return b"%d\n" % self.a
        if tag == b"end":
            r = float(parts[1])
            s2 = int(parts[2])
            terminal = parts[3] == b"terminal"
            if self.on_policy:
                a2 = None if terminal else self.select(s2)
                self.update(self.s, self.a, r, s2, a2, terminal)
            else:
                self.update(self.s, self.a, r, s2, terminal)
            self.agent.end_episode(s2, terminal)
            return None
        if tag == b"init":
            version = int(parts[1])
            if version != PROTOCOL_VERSION:
                raise ValueError(f"protocol version {version}, expected {PROTOCOL_VERSION}")
            n_states, n_actions, seed = int(parts[2]), int(parts[3]), int(parts[4])
            gamma = parts[6]
            params = json.loads(line.split(None, 7)[7]) if len(parts) > 7 else {}
            if gamma != b"-" and "gamma" not in params:
                params["gamma"] = float(gamma)
            _seed(seed)
            agent = self.agent = self.agent_class(n_states, n_actions, **params)
            self.on_policy = bool(getattr(agent, "on_policy", False))
            self.select, self.update = agent.select_action, agent.update
            return b"ready\n"
        if tag == b"close":
            q = self.agent.q_table() if self.agent is not None else None
            if q is None:
                return b"none\n"
            return ("q " + " ".join(repr(float(x)) for x in _flatten(q)) + "\n").encode()
        raise ValueError(f"unknown message {line[:80]!r}")


class _SharedMemory:
    """The protocol's shared-memory transport (docs/agent-protocol.md, "Shared memory"):
    the messages from `start` to `close` arrive in a slot of a region rlsuite maps, and
    the actions go back in another, with no system call per step. Taken only on x86-64,
    whose memory ordering makes plain stores in order visible in order (Python has no
    memory fences)."""

    SIZE, CAP, TO_AGENT, FROM_AGENT = 8192, 4024, 64, 4160

    RLSUITE_SLEEPS, AGENT_SLEEPS = 16, 20
    SYS_FUTEX, FUTEX_WAIT, FUTEX_WAKE = 202, 0, 1  # x86-64 Linux

    def __init__(self, fd):
        self.m = mmap.mmap(fd, self.SIZE)
        self.u32 = struct.Struct("<I")
        if self.m[0:4] != b"RLSM" or self.u32.unpack_from(self.m, 4)[0] != 1:
            raise ValueError("not an rlsuite region")
        self.poll = select.poll()
        self.poll.register(sys.stdin.fileno(), select.POLLIN)
        self.syscall = None
        try:  # sleeping in FUTEX_WAIT, woken by rlsuite; without it, polling stdin
            import ctypes

            self.syscall = ctypes.CDLL(None, use_errno=True).syscall
            base = ctypes.addressof(ctypes.c_char.from_buffer(self.m))
            self.to_agent_addr = ctypes.c_void_p(base + self.TO_AGENT)
            self.from_agent_addr = ctypes.c_void_p(base + self.FROM_AGENT)
            self.timeout = (ctypes.c_long * 2)(0, 1_000_000)  # 1 ms
            self.c_long = ctypes.c_long
        except (ImportError, OSError, AttributeError, TypeError, ValueError):
            self.syscall = None

    @classmethod
    def offered(cls):
        fd = os.environ.get("RLSUITE_AGENT_SHM_FD")
        if fd is None or platform.machine().lower() not in ("x86_64", "amd64"):
            return None
        try:
            return cls(int(fd))
        except (OSError, ValueError):
            return None

    def last(self):
        """The number of rlsuite's last message (read it before answering `ready shm`)."""
        return self.u32.unpack_from(self.m, self.TO_AGENT)[0]

    def wait(self, want):
        """Wait for message `want`; its bytes, or None when rlsuite is gone."""
        m, unpack, at = self.m, self.u32.unpack_from, self.TO_AGENT
        if unpack(m, at)[0] != want:
            now = time.perf_counter
            t = now()
            spin = min(unpack(m, 8)[0], 1000) * 1e-6  # busy-wait this long first
            while unpack(m, at)[0] != want and now() - t < spin:
                pass
            pack, flag = self.u32.pack_into, self.AGENT_SLEEPS
            while True:
                cur = unpack(m, at)[0]
                if cur == want:
                    break
                if self.syscall is None:
                    if self.poll.poll(1) and unpack(m, at)[0] != want:
                        return None  # stdin closed: rlsuite ended
                    continue
                pack(m, flag, 1)  # then look again, then sleep while it is `cur`
                if unpack(m, at)[0] == cur:
                    self.syscall(
                        self.c_long(self.SYS_FUTEX),
                        self.to_agent_addr,
                        self.c_long(self.FUTEX_WAIT),
                        self.c_long(cur),
                        self.timeout,
                        None,
                        self.c_long(0),
                    )
                pack(m, flag, 0)
                if unpack(m, at)[0] != want and self.poll.poll(0):
                    return None  # stdin closed: rlsuite ended
        n = min(unpack(m, at + 4)[0], self.CAP)
        return m[at + 8 : at + 8 + n]

    def answer(self, seq, data):
        m, at = self.m, self.FROM_AGENT
        m[at + 8 : at + 8 + len(data)] = data
        self.u32.pack_into(m, at + 4, len(data))
        self.u32.pack_into(m, at, seq)
        if self.syscall is not None and self.u32.unpack_from(m, self.RLSUITE_SLEEPS)[0]:
            self.syscall(
                self.c_long(self.SYS_FUTEX),
                self.from_agent_addr,
                self.c_long(self.FUTEX_WAKE),
                self.c_long(1),
            )


def _serve_shm(shm, session, last, write, flush):
    """One repetition's messages through shared memory, up to `close` (answered on
    stdout). False when rlsuite is gone."""
    while True:
        want = (last + 1) & 0xFFFFFFFF
        msg = shm.wait(want)
        if msg is None:
            return False
        last = want
        reply = None
        for line in msg.splitlines():
            reply = session.handle(line)
            if line == b"close":
                write(reply)
                flush()
                return True
        if reply is not None:
            shm.answer(want, reply)


def run(agent_class, stdin=None, stdout=None):
    """Serve rlsuite on stdin/stdout until it closes stdin. Takes the shared-memory
    transport when rlsuite offers it (and stdin/stdout are the process's own)."""
    inp = stdin or sys.stdin.buffer
    out = stdout or sys.stdout.buffer
    write, flush = out.write, out.flush
    shm = _SharedMemory.offered() if stdin is None and stdout is None else None
    session = _Session(agent_class)
    try:
        for line in inp:
            reply = session.handle(line)
            if shm is not None and reply == b"ready\n":
                last = shm.last()  # before answering: the first message may follow at once
                write(b"ready shm\n")
                flush()
                if not _serve_shm(shm, session, last, write, flush):
                    return
            elif reply is not None:
                write(reply)
                flush()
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
