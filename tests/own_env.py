"""An environment defined outside thesislib, as a reader's own module (used by test_own_environment.py)."""

import numpy as np

from thesislib.envs.descriptors import GridDescriptor


class Drifter:
    """A point steered by velocity commands for 15 steps, then coasting with drag; the behaviour is where it ends."""

    obs_dim, act_dim = 2, 2
    max_steps, act_steps = 60, 15
    dt = 0.1
    descriptor = GridDescriptor(names=("x", "y"), lows=(-2.0, -2.0), highs=(2.0, 2.0), bins=(16, 16))

    def __init__(self, drag: float = 0.2):
        self.drag = drag

    def reset(self, *, seed=None, options=None):
        self.p, self.v, self.t = np.zeros(2), np.zeros(2), 0
        return self.p.copy(), {}

    def step(self, action):
        if self.t < self.act_steps:
            self.v = np.tanh(np.asarray(action, dtype=float))
        else:
            self.v = self.v * (1.0 - self.drag)
        self.p = self.p + self.v * self.dt
        self.t += 1
        return self.p.copy(), 0.0, bool(self.t > self.act_steps and np.abs(self.v).max() < 1e-3), False, {}

    def joint_speeds(self):
        return self.v.copy()

    def trace(self):
        return float(self.p[0]), float(self.p[1])

    def behaviour(self):
        return self.p.copy()


class NoDescriptor:
    """Lacks most of the protocol."""

    obs_dim, act_dim = 2, 2

    def reset(self):
        pass
