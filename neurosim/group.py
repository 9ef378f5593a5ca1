"""The group contract: what a group type declares and what it may touch.

A group type is one Python class, registered under its YAML name::

    from neurosim import Group, Input, Param, Port, register_group

    @register_group("basic.leaky")
    class Leaky(Group):
        '''Leaky integrator: τ dV/dt = −V + Σ_j w_ij x_j, y = [V]⁺ ...'''
        params = {"tau": Param(10.0, float, low=0, open_low=True, unit="steps", doc="time constant τ")}
        roles = {"in": Input(required=True, multiple=True, doc="excitatory input")}
        state = ("v",)

        def setup(self, inputs):
            self.v = np.zeros(self.n, np.float32)
            return {"out": Port(self.shape)}

        def step(self):
            s = self.weighted_sum("in")
            self.v += (s - self.v) / self.p.tau
            np.maximum(self.v, 0, out=self.out["out"])

The engine owns the memory: it allocates the outputs declared by :meth:`Group.setup`
and the group fills them in place (``self.out["out"][...] = ...``), never replacing
them. A group reads only its inputs and its own state and writes only its outputs
and state — the invariant that lets groups of one generation run on parallel
threads without locks. Recruitment (one-shot learning of a new neuron) is the
group's decision (:meth:`Group.recruit`); applying the weight change is the job of
the learning rule attached to the incoming link, in the learning phase after the
groups of the tick.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .errors import BuildError, SimulationError
from .params import Param, ParamValues

if TYPE_CHECKING:  # pragma: no cover
    from .links import InputLink


@dataclass(frozen=True)
class Port:
    """An output of a group as :meth:`Group.setup` sizes it: its shape and dtype,
    fixed at build time (its documentation is the class's :class:`Output`)."""

    shape: tuple[int, ...]
    dtype: Any = np.float32

    def __post_init__(self):
        shape = (self.shape,) if isinstance(self.shape, (int, np.integer)) else tuple(int(s) for s in self.shape)
        object.__setattr__(self, "shape", shape)
        object.__setattr__(self, "dtype", np.dtype(self.dtype))

    @property
    def size(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64))


@dataclass(frozen=True)
class Output:
    """An output as a group type declares it on its class: documentation, dtype
    and unit, without building anything (``neurosim list``, checks); its shape is
    the :class:`Port` that :meth:`Group.setup` returns. ``optional``: only some
    configurations have it (e.g. an output fed only when a role is linked)."""

    doc: str = ""
    dtype: Any = np.float32
    optional: bool = False

    def __post_init__(self):
        object.__setattr__(self, "dtype", np.dtype(self.dtype))


@dataclass(frozen=True)
class Input:
    """A role through which links feed a group.

    ``topologies`` restricts the link types accepted (``None``: any); ``dtype``
    restricts the kind of the source array (``"float"``, ``"bool"``, ``"int"``,
    ``"number"``); ``ndim`` / ``size`` constrain the source shape
    (checked at build time, with the link named in the error)."""

    doc: str = ""
    required: bool = False
    multiple: bool = False
    topologies: tuple[str, ...] | None = None
    dtype: str | None = None
    ndim: int | tuple[int, ...] | None = None
    size: int | None = None


@dataclass(frozen=True)
class InputInfo:
    """What :meth:`Group.setup` knows of one incoming link: its source's shape
    (``None`` when the source is fed back through a delay and not yet built)."""

    source: str
    shape: tuple[int, ...] | None
    dtype: np.dtype | None
    topology: str


class EndOfData(Exception):
    """Raised by a source group's :meth:`Group.step` when it has nothing more to
    give: the run ends cleanly after the previous step (not an error)."""


class Group:
    """Base class of every group type (see the module docstring for the contract)."""

    #: YAML name; set by the registry decorator.
    type_name: ClassVar[str] = ""
    #: Declared parameters (name → :class:`Param`).
    params: ClassVar[dict[str, Param]] = {}
    #: Rules between parameters (:class:`~neurosim.params.Constraint`), checked at spec time.
    constraints: ClassVar[tuple] = ()
    #: Declared input roles (name → :class:`Input`); bound links are in ``self.inputs``.
    roles: ClassVar[dict[str, Input]] = {}
    #: Neuron shape when the YAML gives no ``size`` (``None``: derived in setup).
    default_size: ClassVar[int | tuple[int, ...] | None] = None
    #: Names of attributes that make up the group's state (saved in checkpoints).
    state: ClassVar[tuple[str, ...]] = ()
    #: State arrays of variable length: a memory that grows over a capacity (or a
    #: list of what was set), whose first axis is its used count. Checkpoints store
    #: the used part; restoring resizes before it sets (the group's ``set_state``),
    #: so the engine checks only their dtype and trailing axes against the network.
    growing: ClassVar[tuple[str, ...]] = ()
    #: Version of the state's meaning: raise it when the same arrays come to mean
    #: something else, so that checkpoints of the old meaning are refused by name
    #: instead of being loaded silently.
    state_version: ClassVar[int] = 1
    #: Whether the group recruits neurons over a preallocated capacity.
    recruits: ClassVar[bool] = False
    #: Where the type's learned memory lives and why, when it is the group's own
    #: state rather than the weights of an incoming link (``neurosim list`` says it).
    memory: ClassVar[str] = ""
    #: Whether it is worth running this group on a worker thread (its kernels
    #: release the GIL). Python-heavy groups set False.
    parallel_safe: ClassVar[bool] = True
    #: The output read by a link that names only the group.
    main_output: ClassVar[str] = "out"
    #: The outputs the type declares (name → :class:`Output`), the one place they
    #: are documented; ``setup`` returns their shapes (and is checked against them).
    outputs: ClassVar[dict[str, Output]] = {}

    def __init__(self, name: str, p: ParamValues, shape: tuple[int, ...] | None,
                 rng: np.random.Generator):
        self.name = name
        self.p = p
        self.shape: tuple[int, ...] | None = shape
        self.rng = rng
        self.out: dict[str, np.ndarray] = {}
        self.inputs: dict[str, tuple[InputLink, ...]] = {}
        self.step_index = 0          # the outer step being computed (set by the engine)
        self.iteration = 0           # the iteration of its inner scale (0 in the outer step; set by the engine)
        self.active = 0              # recruited neurons (when ``recruits``)
        self.learn_mask: np.ndarray | None = None     # neurons learning this tick
        self.recruit_mask: np.ndarray | None = None   # neurons recruited this tick
        self.learning_marked = False  # a neuron was recruited or marked for learning this tick

    @classmethod
    def check_ports(cls, ports: dict[str, Port]) -> str | None:
        """What is wrong with the ports ``setup`` returned against the declared
        :attr:`outputs` (None: they agree, or nothing is declared)."""
        decl = cls.outputs
        if not decl:
            return None
        extra = [k for k in ports if k not in decl]
        missing = [k for k, o in decl.items() if not o.optional and k not in ports]
        wrong = [f"'{k}' is {ports[k].dtype}, declared {decl[k].dtype}" for k in ports
                 if k in decl and ports[k].dtype != decl[k].dtype]
        problems = ([f"undeclared output(s) {', '.join(extra)}"] if extra else []) + \
                   ([f"declared output(s) {', '.join(missing)} not set up"] if missing else []) + wrong
        return "; ".join(problems) or None

    @classmethod
    def output_docs(cls) -> dict[str, str]:
        """One line of documentation per output, from the declarations."""
        return {k: o.doc for k, o in cls.outputs.items()}

    # ------------------------------------------------------------------ build
    @property
    def n(self) -> int:
        """Number of neurons (product of :attr:`shape`)."""
        if self.shape is None:
            raise BuildError(f"group '{self.name}': its size is not known yet "
                             f"(give `size:` in the YAML)")
        return int(np.prod(self.shape, dtype=np.int64))

    @property
    def capacity(self) -> int:
        return self.n

    @classmethod
    def takes_size(cls, size: tuple[int, ...], shape: tuple[int, ...]) -> bool:
        """Whether the YAML ``size:`` was honoured by the group's final ``shape``:
        the shape itself, or the shape of each item of a batch (a leading axis, as
        ``place.pr_batch`` has one row per view). A size that is not honoured is
        refused at build time, never ignored."""
        return tuple(shape) == tuple(size) or tuple(shape[1:]) == tuple(size)

    def setup(self, inputs: dict[str, list[InputInfo]]) -> dict[str, Port]:
        """Allocate state and return the output ports. Called once at build time
        with the shapes of the incoming links; the default is one float32 output
        ``out`` of the group's shape."""
        return {"out": Port(self.shape)}

    def init(self) -> None:
        """Called once after outputs and inputs are bound, before the first step."""

    def step(self) -> None:
        """Compute one tick: read :attr:`inputs`, write :attr:`out` in place."""
        raise NotImplementedError

    def length(self) -> int | None:
        """For sources: how many steps they can produce (a dataset's frame count);
        ``neurosim run`` without ``--steps`` runs the shortest source to its end.
        ``None`` (default): unbounded."""
        return None

    # ------------------------------------------------------------- inputs
    def x(self, role: str) -> np.ndarray:
        """The activity of the single link feeding ``role`` (at the link's delay)."""
        links = self.inputs.get(role, ())
        if not links:
            raise SimulationError(f"group '{self.name}': no link feeds role '{role}'")
        return links[0].x

    def has_input(self, role: str) -> bool:
        return bool(self.inputs.get(role))

    def weighted_sum(self, role: str) -> np.ndarray:
        """Σ over the links of ``role`` of each link's projection (W·x for
        ``one_to_all``, w∘x for ``one_to_one``, the stencil for
        ``one_to_neighborhood``, x for ``passthrough``), shaped like the group.
        Returns a buffer owned by the group (overwritten at the next call)."""
        links = self.inputs.get(role, ())
        if len(links) == 1:
            return links[0].project()
        buf = self._sum_buffers.get(role)
        if buf is None:
            buf = np.zeros(self.shape, np.float32)
            self._sum_buffers[role] = buf
        buf[...] = 0
        for link in links:
            buf += link.project()
        return buf

    def modulation(self, role: str, default: float = 0.0) -> float:
        """Sum of the scalar modulation links feeding ``role`` (``default`` if none)."""
        links = self.inputs.get(role, ())
        if not links:
            return default
        return float(sum(link.scalar() for link in links))

    @property
    def _sum_buffers(self) -> dict[str, np.ndarray]:
        d = self.__dict__.get("_sum_bufs")
        if d is None:
            d = self.__dict__["_sum_bufs"] = {}
        return d

    # -------------------------------------------------------- recruitment
    def recruit(self) -> int:
        """Take the next free neuron of the preallocated capacity and mark it for
        the copy rules of the incoming links (``one_shot``, ``binary_one_shot``,
        applied in the learning phase). Returns its index, or -1 when the capacity
        is exhausted (recruiting never reallocates; the group keeps working with
        what it has learned)."""
        if self.active >= self.capacity:
            return -1
        idx = self.active
        self.active += 1
        self._masks()
        self.recruit_mask[idx] = True
        self.learn_mask[idx] = True
        self.learning_marked = True
        return idx

    def mark_learning(self, idx) -> None:
        """Mark neuron(s) ``idx`` (flat index, slice or mask) for the slow rules of
        this tick (``leaky_prototype``): e.g. the winner adapting its prototype."""
        self._masks()
        self.learn_mask[idx] = True
        self.learning_marked = True

    def prepare_learning(self) -> None:
        """Allocate the learn and recruit masks (the engine calls this when a link
        with a rule feeds the group)."""
        self._masks()

    def _masks(self):
        if self.learn_mask is None:
            self.learn_mask = np.zeros(self.n, bool)
        if self.recruit_mask is None:
            self.recruit_mask = np.zeros(self.n, bool)

    def clear_learning(self) -> None:
        """Called by the engine after the learning phase of the tick."""
        self.learn_mask[...] = False
        self.recruit_mask[...] = False
        self.learning_marked = False

    # -------------------------------------------------------------- state
    def get_state(self) -> dict[str, np.ndarray]:
        """The group's state as arrays (checkpoints). Default: the attributes named
        in :attr:`state`, plus ``active`` for recruiting groups."""
        d = {k: np.asarray(getattr(self, k)).copy() for k in self.state}
        if self.recruits:
            d["active"] = np.asarray(self.active, np.int64)
        return d

    def state_array(self, name: str) -> np.ndarray:
        """The current value of state array ``name`` (its used part for a growing
        one), without a copy: for recording and watching learned memory."""
        return np.asarray(getattr(self, name))

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Load what :meth:`get_state` returned; arrays are copied in place so that
        references handed out at build time stay valid."""
        for k in self.state:
            cur = getattr(self, k)
            new = state[k]
            if isinstance(cur, np.ndarray) and cur.ndim > 0:
                if cur.shape != new.shape:
                    raise BuildError(f"group '{self.name}': state '{k}' has shape {new.shape} "
                                     f"in the checkpoint, {cur.shape} in the network")
                np.copyto(cur, new, casting="same_kind")
            elif isinstance(cur, np.ndarray):
                cur[...] = new
            else:
                setattr(self, k, type(cur)(new.item()) if cur is not None and np.ndim(new) == 0 else new)
        if self.recruits:
            self.active = int(state["active"])

    # ------------------------------------------------------- contract tests
    @classmethod
    def example_inputs(cls, params: ParamValues, rng: np.random.Generator) -> dict[str, list[np.ndarray]]:
        """Example input arrays per role, to drive the group without the runtime in
        the shared contract tests. Groups with required inputs override this."""
        return {}

    @classmethod
    def example_params(cls, tmp_path) -> dict:
        """Params to build the group with in the contract tests, for types whose
        defaults need a resource (a vocabulary file, a dataset path); ``tmp_path``
        is a scratch folder to write such a resource into."""
        return {}

    @classmethod
    def example_links(cls) -> dict[str, dict]:
        """Per role, the link the contract tests feed it through, e.g.
        ``{"in": {"type": "one_to_all", "learning": "one_shot"}}`` (default: the
        role's first accepted link type, no learning)."""
        return {}

    @classmethod
    def example_size(cls) -> int | tuple[int, ...] | None:
        """A size to build the group with in the contract tests."""
        return cls.default_size if cls.default_size is not None else 16

    @classmethod
    def family(cls) -> str:
        return cls.type_name.split(".", 1)[0] if "." in cls.type_name else "other"

    def __repr__(self):
        return f"<{type(self).__name__} '{self.name}' ({self.type_name}) shape={self.shape}>"
