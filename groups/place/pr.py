"""Pr: landmark recognition against one-shot learned local views (LPMP's *what*)."""
from __future__ import annotations

import math

import numpy as np

from neurosim import BuildError, Group, Input, Output, Param, Port, register_group

from .kernels import (batch_distance_kernel, block_partition, block_sums_kernel, prototype_distance_kernel,
                      pruned_distance_kernel, recognition_kernel)


class _PrunedScan:
    """The state of the pruned landmark scan of Pr (both forms): the block sums
    of the learned prototypes (synced lazily: a prototype is written once, at its
    recruitment) and the scratch of :func:`pruned_distance_kernel`, allocated once."""

    def __init__(self, view_shape, capacity: int, n_views: int):
        self.fine_of, self.coarse_of, nf, nc = block_partition(view_shape)
        self.wfine = np.zeros((capacity, nf), np.float32)
        self.wcoarse = np.zeros((capacity, nc), np.float32)
        self.vfine = np.zeros((n_views, nf), np.float32)
        self.vcoarse = np.zeros((n_views, nc), np.float32)
        self.lbc = np.zeros((n_views, capacity), np.float32)
        self.top = np.zeros((n_views, 8), np.float32)
        self.seeds = np.zeros((n_views, 8), np.int64)
        self.synced = 0

    def sync(self, w, active: int) -> None:
        if active < self.synced:              # state reloaded: recompute all
            self.synced = 0
        if active > self.synced:
            block_sums_kernel(w, self.synced, active, self.fine_of, self.coarse_of, self.wfine, self.wcoarse)
            self.synced = active

    def distances(self, w, views, valid, active: int, keep: int, out) -> None:
        """out[p, k] = mean |w_k − views_p| for the landmarks that can be among the
        ``keep`` nearest of view p, PRUNED for the others (exact: see the kernel)."""
        self.sync(w, active)
        if keep > self.top.shape[1]:
            self.top = np.zeros((self.top.shape[0], max(keep, 2 * self.top.shape[1])), np.float32)
            self.seeds = np.zeros(self.top.shape, np.int64)
        block_sums_kernel(views, 0, views.shape[0], self.fine_of, self.coarse_of, self.vfine, self.vcoarse)
        pruned_distance_kernel(w, self.wfine, self.wcoarse, views, self.vfine, self.vcoarse, valid, active, keep,
                               self.lbc, self.top, self.seeds, out)


@register_group("place.pr")
class LandmarkRecognition(Group):
    """Pr — recognition of the current local view by one-shot learned landmarks.

        L_k(t) = f^RT( 1 − (1 / X_l Y_l) Σ_ij |ω_ij,k^{I−Pr} − I_ij(t)| ),   f^RT(x) = [x − RT]⁺ / (1 − RT)
        Δω_ij,k^{I−Pr} = I_ij(t) · R_k^{Pr}(t)                 (one-shot, at the recruitment)
        soft competition: only the W largest L_k stay, W = max(W₀, ⌈(W/N_L)·N_L⌉)
        strict competition (``competition: wta``): W = 1

    ``../shared/papers/000_561db3bc90fe481a.txt`` sect. 2.1 (L_k, one-shot learning)
    and sect. 4 (soft competition: a maximum number of interpretations W over a
    safety threshold RT, rescaled by f^RT; W/N_L above a confidence ratio; Tab. 1
    "Nb. Int." = 4). The paper writes f^RT of the mean distance; since f^RT
    increases, we apply it to the similarity 1 − mean distance (views in [0, 1]).

    The prototypes are the weights of the ``view`` link (``one_to_all``,
    ``weights: zeros``, ``learning: one_shot``): the group recruits, the rule copies.
    Recruitment: while the ``learn`` signal is on (a place is being learned: the
    learning of a location triggers the learning of all its landmarks, sect. 2.3),
    each valid view recruits a neuron, unless a learned landmark already recognises
    it perfectly (similarity ≥ ``reuse``; then that neuron is the landmark, sect. 3
    "the learning (or the perfect recognition) of a landmark"). With ``novelty`` set,
    a view none of whose landmarks reach that similarity is recruited too (no
    learn signal needed). A recruited neuron has L = 1 at once.
    ``landmark`` outputs the neuron learned (or reused) at this iteration, −1 else.

    One view per step (inner time scale, one focus point per iteration); the
    ``valid`` modulation (the focus group's ``point_valid``) silences the group
    when there is no point.

    Only the W best L_k survive the competition, so the scan of the learned
    landmarks is pruned exactly: block-sum lower bounds of mean|w − I| (triangle
    inequality) reject the landmarks that cannot be among the W nearest before
    their distance is computed (``kernels.pruned_distance_kernel``; the outputs
    are the same to the bit as the full scan's, which ``pruning: false`` runs).

    Params: ``threshold`` RT; ``interpretations`` W₀; ``interpretation_ratio``
    W/N_L; ``competition`` soft | wta; ``reuse``; ``novelty``; ``pruning``.
    """

    params = {
        "threshold": Param(0.8, float, low=0, high=1, open_high=True, runtime=True,
                           doc="recognition threshold RT of f^RT (similarity 1 − mean|w − I|)"),
        "interpretations": Param(4, int, low=1, doc="number of interpretations W kept (Tab. 1 'Nb. Int.')"),
        "interpretation_ratio": Param(0.0, float, low=0, high=1,
                                      doc="minimum ratio W/N_L of interpretations to learned landmarks (sect. 4)"),
        "competition": Param("soft", str, choices=("soft", "wta"),
                             doc="soft: the W best interpretations; wta: strict competition (one winner)"),
        "reuse": Param(1.0, float, low=0, high=1,
                       doc="while learning, a landmark with similarity ≥ reuse is reused instead of recruiting"),
        "novelty": Param(None, float, low=0, high=1, nullable=True,
                         doc="recruit without learn signal when the best similarity is below this (null: never)"),
        "pruning": Param(True, bool, doc="skip, by exact lower bounds, the landmarks that cannot be among the "
                                         "W kept (same outputs; false: scan them all)"),
    }
    roles = {
        "view": Input(required=True, topologies=("one_to_all",),
                      doc="current local view I (X_l × Y_l); the link's weights are the prototypes"),
        "learn": Input(topologies=("modulation",), doc="> 0: learn the current view as a landmark"),
        "valid": Input(topologies=("modulation",), doc="≤ 0: no focus point (the group is silent)"),
    }
    recruits = True
    default_size = 2048
    outputs = {
        "out": Output("L_k after the competition", np.float32),
        "winner": Output("most active landmark (−1: none)", np.int64),
        "landmark": Output("landmark learned or reused at this step (−1: none)", np.int64),
        "recruited": Output("a neuron was recruited", np.bool_),
        "count": Output("number N_L of learned landmarks", np.float32),
    }

    def setup(self, inputs):
        self._dist = np.zeros((1, self.n), np.float32)
        self._ones = np.ones(1, np.float32)
        shape = inputs["view"][0].shape
        self._view_shape = tuple(shape) if shape else (1,)
        return {"out": Port(self.shape), "winner": Port((1,), np.int64), "landmark": Port((1,), np.int64),
                "recruited": Port((1,), np.bool_), "count": Port((1,), np.float32)}

    def init(self):
        rule = self.inputs["view"][0].rule
        if rule is None:
            raise BuildError(f"group '{self.name}': the `view` link needs `learning: one_shot` "
                             f"(and `weights: zeros`) to store the landmark prototypes")
        # the bounds cache the prototypes' block sums: only for rules that write a row once
        self._scan = (_PrunedScan(self._view_shape, self.n, 1)
                      if rule.type_name == "one_shot" and self.p.pruning else None)

    def set_state(self, state):
        super().set_state(state)
        if getattr(self, "_scan", None) is not None:
            self._scan.synced = 0

    def n_keep(self) -> int:
        if self.p.competition == "wta":
            return 1
        return max(self.p.interpretations, int(math.ceil(self.p.interpretation_ratio * self.active)))

    def step(self):
        p = self.p
        out = self.out["out"].reshape(-1)
        o = self.out
        o["landmark"][0] = -1
        o["recruited"][0] = False
        valid = self.modulation("valid", 1.0) > 0.0
        if not valid:
            out[:] = 0.0
            o["winner"][0] = -1
            o["count"][0] = self.active
            return
        link = self.inputs["view"][0]
        best_sim = -1.0
        best_k = -1
        active = self.active
        keep = self.n_keep()
        dist = self._dist[0]
        if active:
            x = link.x.reshape(1, -1)
            if x.dtype != np.float32:
                x = x.astype(np.float32)
            if self._scan is not None:
                self._scan.distances(link.w, x, self._ones, active, keep, self._dist)
            else:
                prototype_distance_kernel(link.w, x[0], active, dist)
            best_k = int(np.argmin(dist[:active]))
            best_sim = 1.0 - float(dist[best_k])
        winner = recognition_kernel(dist, active, np.float32(p.threshold), keep, out)
        learn = self.modulation("learn", 0.0) > 0.0
        novel = p.novelty is not None and best_sim < p.novelty
        if learn or novel:
            if learn and best_k >= 0 and best_sim >= p.reuse:
                o["landmark"][0] = best_k
            else:
                new = self.recruit()
                if new >= 0:
                    out[new] = 1.0
                    winner = new
                    o["landmark"][0] = new
                    o["recruited"][0] = True
        o["winner"][0] = winner
        o["count"][0] = self.active

    @classmethod
    def example_inputs(cls, params, rng):
        return {"view": [rng.random((8, 8), dtype=np.float32)], "learn": [np.ones(1, np.float32)]}

    @classmethod
    def example_links(cls):
        return {"view": {"type": "one_to_all", "learning": "one_shot", "weights": {"init": "zeros"}},
                "learn": {"type": "modulation"}}

    @classmethod
    def example_size(cls):
        return 16


@register_group("place.pr_batch")
class LandmarkRecognitionBatch(Group):
    """Pr over all the local views of a panorama at once (batch form of ``place.pr``).

        L_pk(t) = f^RT( 1 − (1 / X_l Y_l) Σ_ij |ω_ij,k − I_ij^p(t)| ),  p = 1 … P (the focus points)
        soft competition per view: the W best L_pk kept, W = max(W₀, ⌈(W/N_L)·N_L⌉); wta: W = 1
        Δω_ij,k = I_ij^p(t) · R_k(t)

    ``../shared/papers/000_561db3bc90fe481a.txt`` sect. 2.1 and 4, exactly as
    ``place.pr`` explores the focus points one per inner iteration, but fed the
    (P, Y, X) batch of ``vision.log_polar_views`` and the focus ``valid`` mask in
    one outer step. The views are taken in saliency order, as the inner scale
    does: while learning, view p sees the landmarks recruited for views < p. The
    distances of all the views to the landmarks of earlier panoramas are computed
    in one pass over the prototypes (numba), which reads each prototype once
    instead of P times, and pruned exactly as in ``place.pr`` (block-sum lower
    bounds: only the landmarks that can be among a view's W best are compared);
    those to the landmarks recruited within the panorama are added view by view. The prototypes are the
    group's own state (the pruned copy of the I→Pr weights), not a link's weights,
    since a dense link from a batch would be P times too wide.

    Outputs: ``out`` (P, N_Pr) L per view; ``landmark`` (P,) the neuron learned or
    reused by each view (−1: none); ``winner`` (P,); ``count`` N_L. Params: as
    ``place.pr``.
    """

    params = dict(LandmarkRecognition.params)
    roles = {
        "views": Input(required=True, ndim=(2, 3), dtype="float",
                       doc="the panorama's local views (P, Y, X) or (P, X_l·Y_l)"),
        "mask": Input(ndim=1, dtype="number", doc="1 for the valid views (P,) (focus `valid`); default all"),
        "learn": Input(topologies=("modulation",), doc="> 0: learn the panorama's views as landmarks"),
    }
    outputs = {
        "out": Output("L_pk after the competition, one row per view (P, N_Pr)", np.float32),
        "winner": Output("most active landmark of each view (P,) (−1: none)", np.int64),
        "landmark": Output("landmark learned or reused by each view (P,) (−1: none)", np.int64),
        "count": Output("number N_L of learned landmarks", np.float32),
    }
    recruits = True
    default_size = 2048
    state = ("prototypes",)
    memory = ("the landmark prototypes ω_k, a pruned copy of the views: a dense link from a batch of P views "
              "would be P times too wide")

    def setup(self, inputs):
        shape = inputs["views"][0].shape
        p = int(shape[0])
        d = int(np.prod(shape[1:]))
        cap = self.n
        self.capacity_ = cap
        self.prototypes = np.zeros((cap, d), np.float32)
        self._scan = _PrunedScan(tuple(shape[1:]), cap, p) if self.p.pruning else None
        self._dist = np.zeros((p, cap), np.float32)
        self._views = np.zeros((p, d), np.float32)
        self._mask = np.ones(p, np.float32)
        self.shape = (p, cap)
        return {"out": Port((p, cap)), "winner": Port((p,), np.int64), "landmark": Port((p,), np.int64),
                "count": Port((1,), np.float32)}

    @property
    def capacity(self) -> int:
        return self.capacity_

    def _masks(self):
        if self.learn_mask is None:
            self.learn_mask = np.zeros(self.capacity_, bool)
        if self.recruit_mask is None:
            self.recruit_mask = np.zeros(self.capacity_, bool)

    n_keep = LandmarkRecognition.n_keep

    def set_state(self, state):
        super().set_state(state)
        if self._scan is not None:
            self._scan.synced = 0

    def step(self):
        p = self.p
        o = self.out
        out = o["out"]
        self._views[...] = self.x("views").reshape(self._views.shape)
        if self.has_input("mask"):
            self._mask[:] = self.x("mask").reshape(-1)
        out[...] = 0.0
        o["winner"][:] = -1
        o["landmark"][:] = -1
        learn = self.modulation("learn", 0.0) > 0.0
        rt = np.float32(p.threshold)
        # distances to the prototypes learned before this panorama: one pass for all views
        active0 = self.active
        keep = self.n_keep()
        if active0:
            if self._scan is not None:
                # the views recruiting in this panorama may raise W = ⌈(W/N_L)·N_L⌉: prune for the largest
                scan_keep = keep
                if (learn or p.novelty is not None) and p.competition != "wta":
                    grown = active0 + int(np.count_nonzero(self._mask > 0))
                    scan_keep = max(keep, p.interpretations, int(math.ceil(p.interpretation_ratio * grown)))
                self._scan.distances(self.prototypes, self._views, self._mask, active0, scan_keep, self._dist)
            else:
                batch_distance_kernel(self.prototypes, self._views, self._mask, active0, self._dist)
        if not learn and p.novelty is None:
            for i in np.flatnonzero(self._mask > 0):
                o["winner"][i] = recognition_kernel(self._dist[i], active0, rt, keep, out[i])
        else:
            for i in np.flatnonzero(self._mask > 0):
                self._view_in_order(i, learn, rt, active0)
        o["count"][0] = self.active

    def _view_in_order(self, i, learn, rt, active0):
        """View i as the inner scale sees it: recognition by the landmarks learned
        before it (those of earlier panoramas, already in the row, and those
        recruited by the views before it in this one), then recruitment."""
        p, o = self.p, self.out
        d = self._dist[i]
        if self.active > active0:
            prototype_distance_kernel(self.prototypes[active0:], self._views[i], self.active - active0,
                                      d[active0:])
        best_k, best_sim = -1, -1.0
        if self.active:
            best_k = int(np.argmin(d[:self.active]))
            best_sim = 1.0 - float(d[best_k])
        winner = recognition_kernel(d, self.active, rt, self.n_keep(), o["out"][i])
        novel = p.novelty is not None and best_sim < p.novelty
        if learn or novel:
            if learn and best_k >= 0 and best_sim >= p.reuse:
                o["landmark"][i] = best_k
            else:
                new = self.recruit()
                if new >= 0:
                    self.prototypes[new] = self._views[i]
                    o["out"][i, new] = 1.0
                    winner = new
                    o["landmark"][i] = new
        o["winner"][i] = winner

    @classmethod
    def example_inputs(cls, params, rng):
        return {"views": [rng.random((5, 8, 8), dtype=np.float32)],
                "mask": [np.array([1, 1, 1, 0, 1], np.float32)], "learn": [np.ones(1, np.float32)]}

    @classmethod
    def example_links(cls):
        return {"learn": {"type": "modulation"}}

    @classmethod
    def example_size(cls):
        return 16
