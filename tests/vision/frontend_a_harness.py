"""Drive the front-end groups without the runtime, through the engine's
``neurosim.testing.drive`` (real passthrough links): build from params and
input arrays, step at a chosen outer step, swap an input array."""
from __future__ import annotations

import numpy as np

from neurosim.testing import drive


def build(cls, params=None, **inputs):
    """``cls`` built with ``params`` and fed ``inputs`` (role → array); returns
    the group with its outputs allocated and its inputs bound."""
    return drive(cls, dict(params or {}), {role: [np.asarray(a)] for role, a in inputs.items()}).group


def feed(g, **inputs):
    """Replace the arrays the group reads (the link's source activity)."""
    for role, a in inputs.items():
        g.inputs[role][0].x = np.asarray(a)


def run(g, step_index=0, iteration=0):
    """One step at outer step ``step_index`` and inner-scale ``iteration`` (as the
    engine hands them to a group); returns the outputs."""
    g.step_index = step_index
    g.iteration = iteration
    g.step()
    return g.out
