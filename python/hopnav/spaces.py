"""The few Gymnasium space types HopEnv needs, without Gymnasium (not a Debian package).

Each has ``seed(s)``, ``sample()`` and ``contains(x)`` with Gymnasium's meaning; the attributes
(``n``, ``low``, ``high``, ``shape``, ``dtype``, ``spaces``) match, so code written for
``gymnasium.spaces`` reads them the same way.
"""
import numpy as np


class Space:
    def __init__(self, shape, dtype, seed=None):
        self.shape = shape
        self.dtype = np.dtype(dtype) if dtype is not None else None
        self.np_random = np.random.default_rng(seed)

    def seed(self, seed=None):
        self.np_random = np.random.default_rng(seed)
        return [seed]

    def __contains__(self, x):
        return self.contains(x)


class Discrete(Space):
    """Integers 0 .. n - 1."""

    def __init__(self, n, seed=None):
        if int(n) < 1:
            raise ValueError("Discrete needs n >= 1")
        super().__init__((), np.int64, seed)
        self.n = int(n)

    def sample(self):
        return int(self.np_random.integers(self.n))

    def contains(self, x):
        if isinstance(x, (bool, np.bool_)):
            return False
        if isinstance(x, (int, np.integer)):
            return 0 <= int(x) < self.n
        if isinstance(x, np.ndarray) and x.shape == () and np.issubdtype(x.dtype, np.integer):
            return 0 <= int(x) < self.n
        return False

    def __repr__(self):
        return f"Discrete({self.n})"


class Box(Space):
    """Reals in [low, high] per component (bounds may be infinite)."""

    def __init__(self, low, high, shape=None, dtype=np.float64, seed=None):
        low = np.asarray(low, dtype=dtype)
        high = np.asarray(high, dtype=dtype)
        if shape is None:
            shape = np.broadcast(low, high).shape
        low = np.broadcast_to(low, shape).copy()
        high = np.broadcast_to(high, shape).copy()
        if np.any(low > high):
            raise ValueError("Box needs low <= high")
        super().__init__(tuple(shape), dtype, seed)
        self.low, self.high = low, high

    def sample(self):
        lo, hi = self.low, self.high
        finite = np.isfinite(lo) & np.isfinite(hi)
        # Gymnasium's rule: uniform on bounded components, exponential on half-bounded, normal on unbounded.
        x = self.np_random.normal(size=self.shape)
        e = self.np_random.exponential(size=self.shape)
        x = np.where(np.isfinite(lo) & ~np.isfinite(hi), lo + e, x)
        x = np.where(~np.isfinite(lo) & np.isfinite(hi), hi - e, x)
        u = self.np_random.uniform(np.where(finite, lo, 0.0), np.where(finite, hi, 1.0))
        return np.where(finite, u, x).astype(self.dtype)

    def contains(self, x):
        try:
            x = np.asarray(x, dtype=self.dtype)
        except (TypeError, ValueError):
            return False
        return x.shape == self.shape and bool(np.all(x >= self.low)) and bool(np.all(x <= self.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


class Dict(Space):
    """A dict of named spaces."""

    def __init__(self, spaces, seed=None):
        super().__init__(None, None, seed)
        self.spaces = dict(spaces)

    def seed(self, seed=None):
        seeds = np.random.SeedSequence(seed).spawn(len(self.spaces))
        for s, ss in zip(self.spaces.values(), seeds):
            s.seed(int(ss.generate_state(1)[0]))
        return [seed]

    def sample(self):
        return {k: s.sample() for k, s in self.spaces.items()}

    def contains(self, x):
        return isinstance(x, dict) and x.keys() == self.spaces.keys() and all(s.contains(x[k]) for k, s in self.spaces.items())

    def __getitem__(self, key):
        return self.spaces[key]

    def __repr__(self):
        return "Dict(" + ", ".join(f"{k}: {s!r}" for k, s in self.spaces.items()) + ")"
