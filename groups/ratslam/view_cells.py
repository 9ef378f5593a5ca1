"""RatSLAM local view cells: a library of view templates, matched by the mean
absolute difference over column shifts (PCNN–CANN paper
``../shared/papers/004_2e60a4223700f367.txt``, eqs. 9–11).

Lineage: OpenRatSLAM (Ball et al., "OpenRatSLAM: an open source brain-based
SLAM system", Autonomous Robots 34, 2013), ``LocalViewMatch::compare`` and
``on_image``, with its St Lucia configuration as the defaults (60×10 templates
come from ``vision.template``; match threshold 0.085, shift ±5 columns, step 1).

Also ``ratslam.external_view_cells``: view cells whose matches are given by an
external place-recognition front end (the TUC loop proposals), so that the
RatSLAM back end can be run on a dataset without images.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from neurosim import BuildError, Group, Input, Param, Port, register_group

#: d(k) reported for templates not compared (not yet stored, or rejected by the
#: mean prefilter): larger than any mean absolute difference of [0, 1] images.
NOT_COMPARED = np.float32(1e9)


# ----------------------------------------------------------------- kernels
@njit(nogil=True, cache=True, fastmath=True)
def match_kernel(T, means, n, view, view_mean, shift, step, panoramic, prefilter, prefilter_threshold, d_out):
    """Eq. 9 over every stored template k < n and every column shift, eq. 10.

    Non-panoramic (OpenRatSLAM): the view's central columns [shift, X − shift)
    are compared with the template's columns [o, o + X − 2·shift), o = 0, step,
    …, 2·shift; panoramic: every column, the template read at (c + s) mod X for
    s = −shift … shift. d(k, s) = mean absolute difference over the compared
    pixels; d(k) = min_s d(k, s) is written in ``d_out[k]`` (NOT_COMPARED for a
    template the mean prefilter rejects: |mean_k − mean| > prefilter_threshold).
    Returns (b, d(b), s*), b = −1 when nothing was compared."""
    ny, nx = view.shape
    best_k = -1
    best_d = 1e300
    best_s = 0
    if panoramic:
        count = ny * nx
    else:
        count = ny * (nx - 2 * shift)
    inv = 1.0 / count
    w = nx - 2 * shift
    # panoramic: the view rotated by every shift, once per frame, so that each
    # template is compared with flat contiguous copies (vectorised inner loop)
    n_off = (2 * shift) // step + 1
    if panoramic:
        vs = np.empty((n_off, ny, nx), np.float32)
        for q in range(n_off):
            s = q * step - shift
            for r in range(ny):
                for c in range(nx):
                    vs[q, r, (c + s) % nx] = view[r, c]
    else:
        vs = np.empty((1, ny, w), np.float32)
        for r in range(ny):
            for j in range(w):
                vs[0, r, j] = view[r, shift + j]
    for k in range(n):
        if prefilter and abs(means[k] - view_mean) > prefilter_threshold:
            d_out[k] = NOT_COMPARED
            continue
        kd = np.float32(3.4e38)
        ks = 0
        for q in range(n_off):
            o = q * step
            acc = np.float32(0.0)
            if panoramic:
                for r in range(ny):
                    for c in range(nx):
                        acc += abs(vs[q, r, c] - T[k, r, c])
            else:
                for r in range(ny):
                    for j in range(w):
                        acc += abs(vs[0, r, j] - T[k, r, o + j])
            if acc < kd:
                kd = acc
                ks = o - shift
        dk = kd * inv
        d_out[k] = dk
        if dk < best_d:
            best_d = dk
            best_k = k
            best_s = ks
    return best_k, best_d, best_s


def match_reference(T, view, shift, step=1, panoramic=False, means=None, prefilter_threshold=None):
    """Plain-numpy eqs. 9–10 (vectorised over templates and shifts), for the tests:
    returns (d (n,), b, d(b), s*)."""
    T = np.asarray(T, np.float64)
    v = np.asarray(view, np.float64)
    ny, nx = v.shape
    offsets = np.arange(0, 2 * shift + 1, step)
    if panoramic:
        # T[k, r, (c + s) mod X] for each shift s
        cols = (np.arange(nx)[None, :] + (offsets - shift)[:, None]) % nx        # (S, X)
        shifted = T[:, :, cols]                                                   # (n, ny, S, X)
        d = np.abs(shifted - v[None, :, None, :]).mean(axis=(1, 3))              # (n, S)
    else:
        w = nx - 2 * shift
        win = np.lib.stride_tricks.sliding_window_view(T, w, axis=2)[:, :, offsets, :]   # (n, ny, S, w)
        d = np.abs(win - v[None, :, None, shift:shift + w]).mean(axis=(1, 3))
    dk = d.min(axis=1)
    sk = offsets[np.argmin(d, axis=1)] - shift
    if means is not None and prefilter_threshold is not None:
        rej = np.abs(np.asarray(means) - v.mean()) > prefilter_threshold
        dk = np.where(rej, float(NOT_COMPARED), dk)
    if len(dk) == 0 or np.all(dk >= NOT_COMPARED):
        return dk, -1, math.inf, 0
    b = int(np.argmin(dk))
    return dk, b, float(dk[b]), int(sk[b])


# ------------------------------------------------------------------ groups
_OUT_DOC = {
    "out": "local view cell activity L_i: 1 for the active template, 0 elsewhere (capacity,)",
    "id": "index of the active template (the match b, or the template just created)",
    "new": "true when the view was novel (m = 0, eq. 11) and a template was created",
    "best": "best-matching stored template b, even when the view is novel (−1: none)",
    "difference": "d(b) of the best match (eq. 9), 1e9 when nothing was compared",
    "shift": "column shift s* of the best match (view content moved by s* columns in the template)",
    "rel_rad": "heading offset of the match (panoramic: 2π s*/X, rad; 0 otherwise, as OpenRatSLAM)",
    "count": "templates stored",
}


def _view_ports(capacity: int) -> dict[str, Port]:
    return {"out": Port((capacity,), np.float32, _OUT_DOC["out"]),
            "id": Port((1,), np.int64, _OUT_DOC["id"]),
            "new": Port((1,), np.bool_, _OUT_DOC["new"]),
            "best": Port((1,), np.int64, _OUT_DOC["best"]),
            "difference": Port((1,), np.float32, _OUT_DOC["difference"]),
            "shift": Port((1,), np.int32, _OUT_DOC["shift"]),
            "rel_rad": Port((1,), np.float32, _OUT_DOC["rel_rad"]),
            "count": Port((1,), np.int64, _OUT_DOC["count"])}


@register_group("ratslam.view_cells")
class ViewCells(Group):
    """RatSLAM local view cells (OpenRatSLAM ``LocalViewMatch``, St Lucia settings).

        d(k) = (1/w) Σ_n |p_n − p_n^k|, minimised over the column shifts s ∈ [−shift, shift]  (eq. 9)
        b = argmin_k d(k)                                                               (eq. 10)
        m = 1 if d(b) ≤ σ_th else 0                                                     (eq. 11)
        m = 1: the active template is b;  m = 0: the view is stored as template n (one-shot)
        L_i = [i = active]

    ``../shared/papers/004_2e60a4223700f367.txt``, template comparison section;
    p is the current view (the ``vision.template`` output, or the PCNN time
    matrix reduced by it) and w the number of pixels compared. Comparison as in
    OpenRatSLAM's ``compare``: non-panoramic views compare their central columns
    [shift, X − shift) with the template's columns shifted by −shift … shift;
    panoramic views (360° images, e.g. the synthetic world) compare every column
    with the template rotated circularly. The mean prefilter (OpenRatSLAM's fast
    rejection) skips template k when |mean(p^k) − mean(p)| > σ_th + ε, ε = 0.005.
    All templates and shifts are compared in one numba kernel.

    Size: the capacity (templates that can be stored, default 10,000). When it is
    full the view cells keep matching and report the best template as active.
    Params: ``threshold`` σ_th (mean absolute intensity difference, 0.085 in the
    St Lucia configuration; the PCNN–CANN paper uses 0.07), ``shift`` (columns, 5),
    ``step`` (columns, 1).
    """

    params = {
        "threshold": Param(0.085, float, low=0, doc="match threshold σ_th on d(b) (vt_match_threshold)",
                           unit="intensity"),
        "shift": Param(5, int, low=0, doc="columns searched each way (vt_shift_match)", unit="columns"),
        "step": Param(1, int, low=1, doc="column step of the search (vt_step_match)", unit="columns"),
        "panoramic": Param(False, bool, doc="360° views: shifts wrap around (vt_panoramic)"),
        "mean_prefilter": Param(True, bool, doc="skip templates whose mean differs by more than σ_th + ε"),
        "prefilter_epsilon": Param(0.005, float, low=0, doc="ε of the mean prefilter (OpenRatSLAM's epsilon)",
                                   unit="intensity"),
        "learn": Param(True, bool, runtime=True, doc="store novel views (false: only match)"),
    }
    roles = {"view": Input(required=True, dtype="float", ndim=(1, 2),
                           doc="current view template p (ny, nx) or a 1-D profile, values in [0, 1]")}
    state = ("templates", "means", "n_templates")
    default_size = 10000
    recruits = False
    main_output = "out"
    outputs_doc = _OUT_DOC

    def setup(self, inputs):
        shape = inputs["view"][0].shape
        self._view_shape = (1, shape[0]) if len(shape) == 1 else tuple(shape)
        ny, nx = self._view_shape
        if not self.p.panoramic and nx - 2 * self.p.shift < 1:
            raise BuildError(f"group '{self.name}' (ratslam.view_cells): shift = {self.p.shift} leaves no "
                             f"column to compare in a view {nx} columns wide (need 2·shift < {nx})")
        if self.p.panoramic and 2 * self.p.shift + 1 > nx:
            raise BuildError(f"group '{self.name}' (ratslam.view_cells): shift = {self.p.shift} exceeds half "
                             f"the width of the panoramic view ({nx} columns)")
        cap = self.n
        self.templates = np.zeros((cap, ny, nx), np.float32)
        self.means = np.zeros(cap, np.float32)
        self.n_templates = np.zeros((), np.int64)
        self._d = np.full(cap, NOT_COMPARED, np.float32)
        return _view_ports(cap)

    @property
    def differences(self) -> np.ndarray:
        """d(k) of the last step for every stored template (NOT_COMPARED where skipped)."""
        return self._d[: int(self.n_templates)]

    def step(self):
        p = self.p
        view = np.ascontiguousarray(self.x("view"), dtype=np.float32).reshape(self._view_shape)
        vmean = float(view.mean())
        n = int(self.n_templates)
        b, db, s = match_kernel(self.templates, self.means, n, view, vmean, p.shift, p.step, p.panoramic,
                                p.mean_prefilter, p.threshold + p.prefilter_epsilon, self._d)
        self._decide(view, vmean, b, db, s)

    def _decide(self, view, vmean, b, db, s):
        """Eq. 11 and the one-shot storage of a novel view; fills the outputs."""
        p = self.p
        n = int(self.n_templates)
        out = self.out
        novel = b < 0 or db > p.threshold
        if novel and p.learn and n < self.n:
            self.templates[n] = view
            self.means[n] = vmean
            self.n_templates[...] = n + 1
            active, s_act, is_new = n, 0, True
        elif b >= 0:
            active, s_act, is_new = b, s, False
        else:              # nothing stored and nothing may be stored
            active, s_act, is_new = -1, 0, False
        out["out"][:] = 0.0
        if active >= 0:
            out["out"][active] = 1.0
        out["id"][0] = active
        out["new"][0] = is_new
        out["best"][0] = b
        out["difference"][0] = db if b >= 0 else NOT_COMPARED
        out["shift"][0] = s_act
        out["rel_rad"][0] = 2 * math.pi * s_act / self._view_shape[1] if p.panoramic else 0.0
        out["count"][0] = int(self.n_templates)

    def step_reference(self):
        """The same step with :func:`match_reference` (numpy) in place of the kernel."""
        p = self.p
        view = np.asarray(self.x("view"), np.float32).reshape(self._view_shape)
        n = int(self.n_templates)
        _, b, db, s = match_reference(self.templates[:n], view, p.shift, p.step, p.panoramic,
                                      self.means[:n] if p.mean_prefilter else None,
                                      p.threshold + p.prefilter_epsilon if p.mean_prefilter else None)
        self._decide(view, float(view.mean()), b, db, s)

    @classmethod
    def example_inputs(cls, params, rng):
        return {"view": [rng.random((10, 60), dtype=np.float32)]}

    @classmethod
    def example_size(cls):
        return 50


@register_group("ratslam.external_view_cells")
class ExternalViewCells(Group):
    """View cells driven by an external place-recognition front end (no images).

        a(t) = template active at step j  if the best proposal (t → j) has similarity ≥ σ and j ≤ t − gap
        a(t) = a new template             otherwise
        L_i = [i = a(t)]

    For datasets that come with loop-closure proposals instead of images (the
    TUC corridor: ``io.tuc_log.loops`` rows [t2 s, similarity, step of t2],
    best first): every step is a new view unless a proposal points back to an
    earlier step, in which case that step's template is recognised — the
    RatSLAM back end (pose cells, experience map) of
    ``../shared/papers/004_2e60a4223700f367.txt`` then decides whether the
    recognition closes a loop (OpenRatSLAM lineage). ``threshold`` > 1 turns
    every proposal down (odometry only). Outputs as ``ratslam.view_cells``.
    Size: the capacity (templates = steps without a match).
    """

    params = {
        "threshold": Param(0.0, float, low=0, doc="minimum similarity σ of a proposal to be taken as a match"),
        "gap": Param(10, int, low=0, doc="a proposal must point at least this many steps back", unit="steps"),
    }
    roles = {"loops": Input(required=True, ndim=2, dtype="float",
                            doc="proposals (K, ≥3): [time, similarity, step index], best first, step −1 = none"),
             "n_loops": Input(required=False, doc="number of valid proposal rows (default: rows with step ≥ 0)")}
    state = ("step_template", "n_templates", "t")
    default_size = 10000
    main_output = "out"
    outputs_doc = _OUT_DOC

    def setup(self, inputs):
        cap = self.n
        self.step_template = np.full(max(cap * 4, 1024), -1, np.int64)     # template active at each step
        self.n_templates = np.zeros((), np.int64)
        self.t = np.zeros((), np.int64)
        return _view_ports(cap)

    def step(self):
        loops = self.x("loops")
        k = int(loops.shape[0])
        if self.has_input("n_loops"):
            k = min(k, int(np.asarray(self.x("n_loops")).reshape(-1)[0]))
        t = int(self.t)
        if t >= self.step_template.size:        # grow the step → template table (not a state shape change
            grown = np.full(self.step_template.size * 2, -1, np.int64)   # visible to checkpoints of
            grown[: self.step_template.size] = self.step_template        # earlier runs: it only grows)
            self.step_template = grown
        rows = loops[:k]
        ok = (rows[:, 2] >= 0) & (rows[:, 2] <= t - self.p.gap) & (rows[:, 1] >= self.p.threshold)
        out = self.out
        best, sim = -1, 0.0
        if ok.any():
            r = int(np.flatnonzero(ok)[np.argmax(rows[ok, 1])])
            best = int(self.step_template[int(rows[r, 2])])
            sim = float(rows[r, 1])
        n = int(self.n_templates)
        if best >= 0:
            active, is_new = best, False
        elif n < self.n:
            active, is_new = n, True
            self.n_templates[...] = n + 1
        else:
            active, is_new = n - 1, False
        self.step_template[t] = active
        self.t[...] = t + 1
        out["out"][:] = 0.0
        out["out"][active] = 1.0
        out["id"][0] = active
        out["new"][0] = is_new
        out["best"][0] = best
        out["difference"][0] = 1.0 - sim if best >= 0 else NOT_COMPARED
        out["shift"][0] = 0
        out["rel_rad"][0] = 0.0
        out["count"][0] = int(self.n_templates)

    def set_state(self, state):
        # the step table only grows: adopt the checkpoint's length
        self.step_template = np.array(state["step_template"], np.int64)
        self.n_templates[...] = state["n_templates"]
        self.t[...] = state["t"]

    @classmethod
    def example_inputs(cls, params, rng):
        loops = np.array([[3.0, 0.9, 0.0], [-1.0, 0.0, -1.0]], np.float32)
        return {"loops": [loops]}

    @classmethod
    def example_size(cls):
        return 50


__all__ = ["ViewCells", "ExternalViewCells", "match_kernel", "match_reference", "NOT_COMPARED"]
