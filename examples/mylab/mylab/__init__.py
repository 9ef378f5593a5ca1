"""An example of a lab's own group type, kept in the lab's own package.

Install it next to neurosim (``pip install -e examples/mylab``) and the type
``mylab.oja`` is available in every network file and in ``neurosim list``."""
import numpy as np
from numba import njit

from neurosim import Group, Input, Output, Param, Port, register_group


@njit(nogil=True, cache=True)
def _oja(w, x, eta, y_out):
    y = 0.0
    for j in range(x.size):
        y += w[j] * x[j]
    for j in range(x.size):
        w[j] += eta * y * (x[j] - y * w[j])
    y_out[0] = y


@register_group("mylab.oja")
class OjaNeuron(Group):
    """A linear neuron learning the first principal component of its input
    (Oja 1982):

        y = Σ_j w_j x_j,        Δw_j = η · y · (x_j − y · w_j)

    so that w converges to the unit-norm leading eigenvector of E[x xᵀ].
    The weights are the group's own state (saved in checkpoints)."""

    params = {"eta": Param(0.01, float, low=0, open_low=True, doc="learning rate η")}
    roles = {"in": Input(required=True, doc="input vector x")}
    state = ("w",)
    outputs = {
        "out": Output("y, the projection of x on w", np.float32),
        "w": Output("the weight vector w", np.float32),
    }

    def setup(self, inputs):
        n = int(np.prod(inputs["in"][0].shape))
        self.w = self.rng.normal(0, 0.1, n)
        return {"out": Port((1,)), "w": Port((n,))}

    def step(self):
        _oja(self.w, self.x("in").reshape(-1), self.p.eta, self.out["out"])
        self.out["w"][:] = self.w

    @classmethod
    def example_inputs(cls, params, rng):
        return {"in": [rng.normal(size=5).astype(np.float32)]}
