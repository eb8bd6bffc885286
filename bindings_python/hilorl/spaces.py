"""Box spaces: gymnasium.spaces.Box when gymnasium is importable, otherwise a small class with the
same attributes and methods the runtime's spaces need (low, high, shape, dtype, contains, sample,
seed). Either way the box also carries `names` (one feature name per element)."""
import numpy as np

try:  # pragma: no cover - depends on the environment
    from gymnasium.spaces import Box as _GymBox
except ImportError:  # pragma: no cover
    _GymBox = None


class Box:
    """A box of `shape` reals within [low, high] (bounds may be infinite), like gymnasium's Box."""

    def __init__(self, low, high, shape=None, dtype=np.float64, seed=None):
        self.dtype = np.dtype(dtype)
        shape = tuple(shape) if shape is not None else np.shape(low)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), shape).copy()
        if np.any(self.low > self.high):
            raise ValueError("Box: low must not exceed high")
        self.shape = shape
        self._rng = np.random.default_rng(seed)

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        return [seed]

    @property
    def np_random(self):
        return self._rng

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == self.shape and np.can_cast(x.dtype, self.dtype)
                and bool(np.all(x >= self.low)) and bool(np.all(x <= self.high)))

    __contains__ = contains

    def sample(self):
        """Uniform within finite bounds; exponential / normal beyond an infinite one (as gymnasium)."""
        lo, hi = self.low, self.high
        out = np.empty(self.shape, dtype=self.dtype)
        both = np.isfinite(lo) & np.isfinite(hi)
        out[both] = self._rng.uniform(lo[both], hi[both])
        below = np.isfinite(lo) & ~np.isfinite(hi)
        out[below] = lo[below] + self._rng.exponential(size=int(below.sum()))
        above = ~np.isfinite(lo) & np.isfinite(hi)
        out[above] = hi[above] - self._rng.exponential(size=int(above.sum()))
        free = ~np.isfinite(lo) & ~np.isfinite(hi)
        out[free] = self._rng.normal(size=int(free.sum()))
        return out

    def __eq__(self, other):
        return (isinstance(other, Box) and self.shape == other.shape and self.dtype == other.dtype
                and np.array_equal(self.low, other.low) and np.array_equal(self.high, other.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


def box(low, high, names=None):
    """A float64 box over the bounds `low` / `high`, with the features' names."""
    low = np.asarray(low, dtype=np.float64)
    high = np.asarray(high, dtype=np.float64)
    space = (_GymBox or Box)(low=low, high=high, shape=low.shape, dtype=np.float64)
    space.names = list(names) if names is not None else [f"x{i}" for i in range(low.size)]
    return space


def batch(space, n):
    """The box of n stacked observations of `space` (a vector env's observation_space)."""
    out = box(np.tile(space.low, (n, 1)), np.tile(space.high, (n, 1)))
    out.names = list(space.names)
    return out
