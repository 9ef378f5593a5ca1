"""Generic groups: sources, leaky neurons, competition and vigilance-gated
prototype recruitment (an ART-like layer) — the building blocks of the demo
network and of the engine's tests and benchmarks."""
from __future__ import annotations

import numpy as np
from numba import njit

from neurosim import Group, Input, Output, Param, Port, register_group


@register_group("basic.constant")
class Constant(Group):
    """Constant activity: y_i = c."""

    params = {"value": Param(1.0, float, doc="the constant c")}
    outputs = {"out": Output("y_i = c", np.float32)}
    default_size = 1

    def setup(self, inputs):
        return {"out": Port(self.shape)}

    def init(self):
        self.out["out"][...] = self.p.value

    def step(self):
        pass


@register_group("basic.counter")
class Counter(Group):
    """Counts its ticks: y = k (k-th tick since start, modulo ``period`` if > 0);
    ``done`` is true on the last tick of each period (ends an inner scale)."""

    params = {"period": Param(0, int, low=0, doc="wrap the count after this many ticks (0: never)")}
    outputs = {
        "out": Output("y = k, the ticks since start (modulo period if > 0)", np.float32),
        "done": Output("true on the last tick of each period (ends an inner scale)", np.bool_),
    }
    default_size = 1
    state = ("count",)

    def setup(self, inputs):
        self.count = np.zeros((), np.int64)
        return {"out": Port((1,)), "done": Port((1,), np.bool_)}

    def step(self):
        c = int(self.count)
        self.out["out"][0] = c
        period = self.p.period
        self.out["done"][0] = period > 0 and (c + 1) % period == 0
        self.count[...] = (c + 1) % period if period > 0 else c + 1


@register_group("basic.noise")
class Noise(Group):
    """Random activity, drawn anew at every tick from the group's generator:
    y_i ~ U(low, high) or N(mean, std)."""

    params = {
        "distribution": Param("uniform", str, choices=("uniform", "normal"), doc="distribution"),
        "low": Param(0.0, float, doc="uniform lower bound"),
        "high": Param(1.0, float, doc="uniform upper bound"),
        "mean": Param(0.0, float, doc="normal mean"),
        "std": Param(1.0, float, low=0, doc="normal standard deviation"),
    }
    outputs = {"out": Output("y_i ~ U(low, high) or N(mean, std), drawn anew at every tick", np.float32)}
    default_size = 16

    def step(self):
        out = self.out["out"]
        if self.p.distribution == "uniform":
            out[...] = self.rng.uniform(self.p.low, self.p.high, size=out.shape)
        else:
            out[...] = self.rng.normal(self.p.mean, self.p.std, size=out.shape)


@register_group("basic.clusters")
class Clusters(Group):
    """A stream of points from K Gaussian clusters: x(t) = c_{k(t)} + σ·ξ(t), with
    centres c_k ~ U(0, 1)^D drawn once, k(t) uniform, ξ ~ N(0, I). ``label`` is k(t)."""

    params = {
        "clusters": Param(5, int, low=1, doc="number of clusters K"),
        "sigma": Param(0.03, float, low=0, doc="cluster spread σ"),
    }
    outputs = {
        "out": Output("the point x(t) = c_k(t) + σ·ξ(t)", np.float32),
        "label": Output("its cluster k(t)", np.int64),
    }
    default_size = 8
    state = ("centres",)

    def setup(self, inputs):
        self.centres = self.rng.uniform(0, 1, size=(self.p.clusters, self.n)).astype(np.float32)
        return {"out": Port(self.shape), "label": Port((1,), np.int64)}

    def step(self):
        k = int(self.rng.integers(self.p.clusters))
        self.out["label"][0] = k
        noise = self.rng.normal(0.0, self.p.sigma, size=self.n)
        self.out["out"].reshape(-1)[:] = self.centres[k] + noise


@njit(nogil=True, cache=True)
def _leaky_step(v, s, inv_tau, theta, out):
    for i in range(v.size):
        v[i] += (s[i] - v[i]) * inv_tau
        y = v[i] - theta
        out[i] = y if y > 0.0 else 0.0


@njit(nogil=True, cache=True)
def _leaky_step_diag(v, w, x, inv_tau, theta, out):
    # the same update with s = w ∘ x fused in (one one_to_one link, the common case)
    for i in range(v.size):
        v[i] += (w[i] * x[i] - v[i]) * inv_tau
        y = v[i] - theta
        out[i] = y if y > 0.0 else 0.0


@register_group("basic.leaky")
class Leaky(Group):
    """Leaky integrator neurons: each potential V_i relaxes towards its weighted
    input with the time constant τ and fires above the threshold θ.

        τ dV_i/dt = −V_i + Σ_j w_ij x_j − Σ_j w'_ij z_j,     y_i = [V_i − θ]⁺

    discretised with dt = 1 step (V ← V + (s − V)/τ; τ = 1 is an instantaneous
    weighted sum). ``in`` links excite, ``inhibit`` links inhibit."""

    params = {
        "tau": Param(1.0, float, low=1.0, unit="steps", doc="time constant τ (≥ 1 step)"),
        "threshold": Param(0.0, float, doc="firing threshold θ"),
    }
    roles = {
        "in": Input(multiple=True, doc="excitatory input"),
        "inhibit": Input(multiple=True, doc="inhibitory input"),
    }
    outputs = {"out": Output("y_i = [V_i − θ]⁺", np.float32)}
    state = ("v",)

    def setup(self, inputs):
        if self.shape is None:
            shapes = [i.shape for i in inputs["in"] if i.shape is not None]
            if not shapes:
                raise ValueError("give `size:` (it cannot be derived from the inputs)")
            self.shape = shapes[0]
        self.v = np.zeros(self.n, np.float32)
        self._zero = np.zeros(self.n, np.float32)
        self._s = np.zeros(self.n, np.float32)
        return {"out": Port(self.shape)}

    def init(self):
        # bound once: this group is the engine benchmark's unit of work
        self._excite = bool(self.inputs["in"])
        self._inhibit = bool(self.inputs["inhibit"])
        self._inv_tau = np.float32(1.0 / self.p.tau)
        self._theta = np.float32(self.p.threshold)
        self._out = self.out["out"].reshape(-1)
        links = self.inputs["in"]
        self._diag = None
        if len(links) == 1 and not self._inhibit and links[0].topology.layout == "diag":
            self._diag = (links[0].w, links[0].x.reshape(-1))

    def step(self):
        if self._diag is not None:
            _leaky_step_diag(self.v, self._diag[0], self._diag[1], self._inv_tau, self._theta, self._out)
            return
        s = self.weighted_sum("in").reshape(-1) if self._excite else self._zero
        if self._inhibit:
            np.subtract(s, self.weighted_sum("inhibit").reshape(-1), out=self._s)
            s = self._s
        _leaky_step(self.v, s, self._inv_tau, self._theta, self._out)

    @classmethod
    def example_inputs(cls, params, rng):
        return {"in": [rng.random(16, dtype=np.float32)]}


@register_group("basic.wta")
class WinnerTakeAll(Group):
    """Winner-take-all: y_i = x_i if i = argmax_j x_j (and x_i > θ), else 0;
    ``winner`` is the index (−1 when no neuron passes θ)."""

    params = {"threshold": Param(-np.inf, float, doc="minimum activity θ of the winner")}
    roles = {"in": Input(required=True, doc="competing activities")}
    outputs = {
        "out": Output("x_i at the winner i, 0 elsewhere", np.float32),
        "winner": Output("index of the winner (−1: no neuron passes θ)", np.int64),
    }

    def setup(self, inputs):
        shape = inputs["in"][0].shape
        if shape is not None:
            self.shape = shape
        return {"out": Port(self.shape), "winner": Port((1,), np.int64)}

    def step(self):
        x = self.x("in").reshape(-1)
        out = self.out["out"].reshape(-1)
        out[:] = 0
        k = int(np.argmax(x))
        if x[k] > self.p.threshold:
            out[k] = x[k]
            self.out["winner"][0] = k
        else:
            self.out["winner"][0] = -1

    @classmethod
    def example_inputs(cls, params, rng):
        return {"in": [rng.random(16, dtype=np.float32)]}


@register_group("basic.prototypes")
class Prototypes(Group):
    """Vigilance-gated prototype recruitment (ART-like), over a preallocated
    capacity: a free neuron learns the input when no prototype is similar enough.

        s_k = 1 − mean_j |w_kj − x_j|                 (similarity to prototype k)
        if max_k s_k < v (or no prototype yet): recruit k* = next free neuron, s_k* = 1
        y_k = s_k for the learned prototypes, 0 for the free ones

    The prototypes are the weights of the ``in`` link (``one_to_all``); the copy
    w_k* ← x is done by that link's learning rule (``one_shot``), so the same
    group also learns slowly with ``leaky_prototype`` (the winner is marked).
    v is the ``vigilance`` param, or the value of a ``vigilance`` modulation link."""

    params = {"vigilance": Param(0.9, float, low=0, high=1, runtime=True, doc="vigilance v")}
    roles = {
        "in": Input(required=True, topologies=("one_to_all",), doc="input vector; its weights are the prototypes"),
        "vigilance": Input(topologies=("modulation",), doc="overrides the vigilance param"),
    }
    outputs = {
        "out": Output("s_k, similarity to each learned prototype (0 for the free neurons)", np.float32),
        "winner": Output("best (or recruited) prototype k (−1: none)", np.int64),
        "recruited": Output("a prototype was recruited at this tick", np.bool_),
    }
    recruits = True
    default_size = 100

    def setup(self, inputs):
        self._sim = np.zeros(self.n, np.float32)
        return {"out": Port(self.shape), "winner": Port((1,), np.int64), "recruited": Port((1,), np.bool_)}

    @classmethod
    def example_inputs(cls, params, rng):
        return {"in": [rng.random(8, dtype=np.float32)]}

    @classmethod
    def example_links(cls):
        return {"in": {"type": "one_to_all", "learning": "one_shot", "weights": {"init": "zeros"}}}

    def init(self):
        if self.inputs["in"][0].rule is None:
            raise ValueError("the `in` link needs a learning rule (one_shot) to store prototypes")

    def step(self):
        link = self.inputs["in"][0]
        vig = self.modulation("vigilance", self.p.vigilance)
        out = self.out["out"].reshape(-1)
        k = -1
        best = -np.inf
        if self.active:
            d = link.prototype_distance(self.active, self._sim)
            s = 1.0 - d
            k = int(np.argmax(s))
            best = float(s[k])
            out[:self.active] = s
        recruited = best < vig
        if recruited:
            new = self.recruit()
            if new >= 0:
                k = new
                out[new] = 1.0
            else:
                recruited = False
                self.mark_learning(k)
        elif k >= 0:
            self.mark_learning(k)  # the winner, for slow (leaky) learning rules
        self.out["winner"][0] = k
        self.out["recruited"][0] = recruited
