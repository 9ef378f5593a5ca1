"""Links: topologies (how a link connects its source to its target and what its
weights are) and the runtime binding a group reads its inputs through.

A topology is built from the source and target shapes; it owns its weight
arrays and knows how to project the source activity onto the target
(:meth:`Topology.project`). ``one_to_neighborhood`` is a stencil and ``random`` a
CSR matrix: neither is ever expanded to a dense matrix.
"""
from __future__ import annotations

from pathlib import Path
from typing import ClassVar

import numpy as np

from . import kernels
from .errors import BuildError
from .params import Param, ParamValues
from .registry import register_topology


def init_weights(spec: dict, shape: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
    """Weight array from the validated ``weights:`` spec of a link."""
    init = spec.get("init", "constant")
    if init == "zeros":
        return np.zeros(shape, np.float32)
    if init == "constant":
        return np.full(shape, spec.get("value", 1.0), np.float32)
    if init == "uniform":
        return rng.uniform(spec["low"], spec["high"], size=shape).astype(np.float32)
    if init == "normal":
        return rng.normal(spec["mean"], spec["std"], size=shape).astype(np.float32)
    raise BuildError(f"unknown weight init {init!r}")


class Topology:
    """Base class of link types. Subclasses set ``params`` and implement
    :meth:`build` and :meth:`project`."""

    type_name: ClassVar[str] = ""
    params: ClassVar[dict[str, Param]] = {}
    #: Whether learning rules can be attached (the link has a weight array).
    learnable: ClassVar[bool] = True
    #: ``weights:`` used when the YAML gives none.
    default_weights: ClassVar[dict] = {"init": "constant", "value": 1.0}
    #: How the weights are laid out, for learning rules: dense (n_target, n_source)
    #: matrix, diag (one weight per neuron), stencil, sparse, none, scalar.
    layout: ClassVar[str] = "dense"

    def __init__(self, p: ParamValues, src_shape, tgt_shape, weights: dict,
                 rng: np.random.Generator, label: str, base_dir: Path):
        self.p = p
        self.src_shape = tuple(src_shape)
        self.tgt_shape = tuple(tgt_shape) if tgt_shape is not None else None
        self.n_src = int(np.prod(self.src_shape, dtype=np.int64))
        self.n_tgt = int(np.prod(self.tgt_shape, dtype=np.int64)) if self.tgt_shape else 0
        self.weights_spec = weights
        self.rng = rng
        self.label = label
        self.base_dir = base_dir
        self.w: np.ndarray | None = None
        self.out: np.ndarray | None = None
        self.build()

    def fail(self, message: str) -> BuildError:
        return BuildError(f"link {self.label} ({self.type_name}): {message}")

    def need_target_shape(self):
        if self.tgt_shape is None:
            raise self.fail("the target group's size is unknown; give it `size:` in the YAML")

    def build(self) -> None:
        raise NotImplementedError

    def project(self, x: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def get_state(self) -> dict[str, np.ndarray]:
        return {} if self.w is None else {"w": self.w.copy()}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        for k, cur in self.get_state().items():
            new = state[k]
            if new.shape != cur.shape:
                raise self.fail(f"weights '{k}' have shape {new.shape} in the checkpoint, "
                                f"{cur.shape} in the network")
            np.copyto(getattr(self, k), new, casting="same_kind")


@register_topology("passthrough")
class Passthrough(Topology):
    """No weights: the target reads the source activity as it is."""

    learnable = False
    default_weights = {}
    layout = "none"

    def build(self):
        pass

    def project(self, x):
        return x


@register_topology("one_to_one")
class OneToOne(Topology):
    """y_i = w_i · x_i (source and target have the same number of neurons)."""

    layout = "diag"

    def build(self):
        self.need_target_shape()
        if self.n_src != self.n_tgt:
            raise self.fail(f"source has {self.n_src} neurons {self.src_shape}, target has "
                            f"{self.n_tgt} {self.tgt_shape}; one_to_one needs the same number")
        self.w = init_weights(self.weights_spec, (self.n_tgt,), self.rng)
        self.out = np.zeros(self.tgt_shape, np.float32)
        self._out_flat = self.out.reshape(-1)

    def project(self, x):
        np.multiply(self.w, x.reshape(-1), out=self._out_flat)
        return self.out


@register_topology("one_to_all")
class OneToAll(Topology):
    """y_i = Σ_j W_ij x_j, dense W of shape (n_target, n_source)."""

    def build(self):
        self.need_target_shape()
        self.w = init_weights(self.weights_spec, (self.n_tgt, self.n_src), self.rng)
        self.out = np.zeros(self.tgt_shape, np.float32)
        self._out_flat = self.out.reshape(-1)

    def project(self, x):
        np.dot(self.w, x.reshape(-1).astype(np.float32, copy=False), out=self._out_flat)
        return self.out


@register_topology("pattern")
class Pattern(OneToAll):
    """One-to-all with the weight matrix read from a ``.npy`` file (path relative to
    the network file), shape (n_target, n_source)."""

    params = {"file": Param(type=str, doc="the .npy weight file, relative to the network file")}
    default_weights = {}

    def build(self):
        self.need_target_shape()
        path = (self.base_dir / self.p.file)
        try:
            w = np.load(path, allow_pickle=False)
        except FileNotFoundError:
            raise self.fail(f"weight file {path} not found") from None
        except (ValueError, OSError) as e:
            raise self.fail(f"weight file {path} is not a readable .npy array ({e})") from None
        if w.shape != (self.n_tgt, self.n_src):
            raise self.fail(f"weight file {path} has shape {w.shape}, expected "
                            f"({self.n_tgt}, {self.n_src}) (target neurons, source neurons)")
        self.w = np.ascontiguousarray(w, np.float32)
        self.out = np.zeros(self.tgt_shape, np.float32)
        self._out_flat = self.out.reshape(-1)


@register_topology("one_to_neighborhood")
class OneToNeighborhood(Topology):
    """y_i = Σ_{|d| ≤ r} k_d x_{i+d}: a stencil over a 1-D or 2-D group of the same
    shape as its source, with optional wrap-around (rings, tori). The stencil
    weights are (2r+1)^D: ``kernel: gaussian`` (σ in neurons) or from ``weights:``."""

    params = {
        "radius": Param(1, int, low=0, doc="neighbourhood radius r (neurons)"),
        "wrap": Param(False, bool, doc="wrap around the edges (ring / torus)"),
        "kernel": Param("weights", str, choices=("weights", "gaussian"),
                        doc="stencil values: from `weights:` or a Gaussian of width sigma"),
        "sigma": Param(1.0, float, low=0, open_low=True, unit="neurons", doc="Gaussian σ"),
    }
    layout = "stencil"

    def build(self):
        self.need_target_shape()
        if self.src_shape != self.tgt_shape:
            raise self.fail(f"source shape {self.src_shape} differs from target shape {self.tgt_shape}")
        d = len(self.tgt_shape)
        if d not in (1, 2):
            raise self.fail(f"supports 1-D and 2-D groups, got shape {self.tgt_shape}")
        r = self.p.radius
        shape = (2 * r + 1,) * d
        if self.p.kernel == "gaussian":
            ax = np.arange(-r, r + 1, dtype=np.float64)
            g = np.exp(-ax ** 2 / (2 * self.p.sigma ** 2))
            w = g if d == 1 else np.outer(g, g)
            self.w = w.astype(np.float32)
        else:
            self.w = init_weights(self.weights_spec, shape, self.rng)
        self.out = np.zeros(self.tgt_shape, np.float32)

    def project(self, x):
        if self.w.ndim == 1:
            kernels.stencil_1d(x, self.w, self.p.wrap, self.out)
        else:
            kernels.stencil_2d(x, self.w, self.p.wrap, self.p.wrap, self.out)
        return self.out


@register_topology("random")
class Random(Topology):
    """Sparse random connectivity: each (i, j) exists with probability ``density``;
    stored as CSR (indptr, indices, data), never as a dense matrix."""

    params = {
        "density": Param(0.1, float, low=0, high=1, open_low=True, doc="connection probability"),
        "seed": Param(None, int, nullable=True, low=0, doc="connectivity seed (default: from the run seed)"),
    }
    layout = "sparse"

    def build(self):
        self.need_target_shape()
        rng = np.random.default_rng(self.p.seed) if self.p.seed is not None else self.rng
        # Bernoulli(density) per (i, j), drawn in row blocks of ≤ 4M entries so that
        # memory stays bounded; np.nonzero gives the CSR indices already sorted.
        rows_per_block = max(1, 4_000_000 // max(self.n_src, 1))
        counts, cols = [], []
        for start in range(0, self.n_tgt, rows_per_block):
            block = rng.random((min(rows_per_block, self.n_tgt - start), self.n_src)) < self.p.density
            r, c = np.nonzero(block)
            counts.append(np.bincount(r, minlength=block.shape[0]))
            cols.append(c)
        self.indptr = np.zeros(self.n_tgt + 1, np.int64)
        np.cumsum(np.concatenate(counts), out=self.indptr[1:])
        self.indices = np.concatenate(cols).astype(np.int64)
        nnz = int(self.indptr[-1])
        self.w = init_weights(self.weights_spec, (nnz,), rng)
        self.out = np.zeros(self.tgt_shape, np.float32)
        self._out_flat = self.out.reshape(-1)

    def project(self, x):
        kernels.csr_matvec(self.indptr, self.indices, self.w, x.reshape(-1), self._out_flat)
        return self.out

    def get_state(self):
        return {"w": self.w.copy(), "indptr": self.indptr.copy(), "indices": self.indices.copy()}

    def set_state(self, state):
        if state["indptr"].shape != self.indptr.shape or state["indices"].shape != self.indices.shape:
            raise self.fail("the checkpoint's connectivity has a different number of synapses")
        self.indptr[...] = state["indptr"]
        self.indices[...] = state["indices"]
        np.copyto(self.w, state["w"], casting="same_kind")


@register_topology("modulation")
class Modulation(Topology):
    """A scalar neuromodulation signal (vigilance, reward, learn/reset): the target
    reads ``gain · x`` of a one-neuron source through :meth:`Group.modulation`."""

    params = {"gain": Param(1.0, float, doc="factor applied to the signal")}
    learnable = False
    default_weights = {}
    layout = "scalar"

    def build(self):
        if self.n_src != 1:
            raise self.fail(f"a modulation link carries one value; its source has {self.n_src} "
                            f"neurons {self.src_shape}")

    def project(self, x):
        return x

    def scalar(self, x) -> float:
        return self.p.gain * float(x.flat[0])


def read_only(array: np.ndarray) -> np.ndarray:
    """A view of ``array`` that its reader cannot write: a group sees another
    group's outputs (and the delay buffers) read-only; only the owner writes."""
    view = array.view()
    view.flags.writeable = False
    return view


class InputLink:
    """A link as its target group sees it: the source activity at the link's delay
    (``x``), the weights (``w``) and the projection helpers."""

    __slots__ = ("spec", "index", "source", "output", "target", "role", "delay", "topology",
                 "rule", "gate", "x", "_src_array", "_history", "label")

    def __init__(self, spec, index, source, output, target, topology, src_array):
        self.spec = spec
        self.index = index
        self.source = source          # Group
        self.output = output          # output name
        self.target = target          # Group
        self.role = spec.role
        self.delay = spec.delay
        self.topology = topology
        self.rule = None
        self.gate: np.ndarray | None = None
        self.label = f"{source.name}.{output} → {target.name} ({spec.role})"
        self._src_array = src_array
        # delay d ≥ 1: a chain of d copies, [0] = t−1 … [d−1] = t−d; x is the last.
        self._history = [np.zeros_like(src_array) for _ in range(spec.delay)]
        self.x = read_only(self._history[-1] if self._history else src_array)

    @property
    def w(self):
        return self.topology.w

    def project(self) -> np.ndarray:
        return self.topology.project(self.x)

    def scalar(self) -> float:
        return self.topology.scalar(self.x)

    def shift_history(self) -> None:
        h = self._history
        for k in range(len(h) - 1, 0, -1):
            np.copyto(h[k], h[k - 1])
        np.copyto(h[0], self._src_array)

    def prototype_distance(self, active: int, out: np.ndarray) -> np.ndarray:
        """out[k] = mean_j |W_kj − x_j| over the first ``active`` rows (one_to_all)."""
        kernels.prototype_distance(self.topology.w, self.x.reshape(-1).astype(np.float32, copy=False),
                                   active, out)
        return out[:active]

    def max_product(self, active: int, out: np.ndarray) -> np.ndarray:
        """out[k] = max_j W_kj · x_j over the first ``active`` rows (one_to_all)."""
        kernels.max_product(self.topology.w, self.x.reshape(-1).astype(np.float32, copy=False),
                            active, out)
        return out[:active]

    def history_state(self) -> list[np.ndarray]:
        return [h.copy() for h in self._history]

    def set_history(self, arrays) -> None:
        for h, a in zip(self._history, arrays):
            np.copyto(h, a)
