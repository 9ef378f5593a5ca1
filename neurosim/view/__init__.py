"""The live view in the browser (``neurosim run NET --view``, ``neurosim view
RUN_DIR``): the network's graph with each group's activity, a group's outputs,
a neuron's incoming weights, runtime parameters, pause / step / run / save and
a time slider over the last steps.

:mod:`.model` holds what is shown (a run loop observer, or a replay),
:mod:`.frames` the binary frames, :mod:`.server` the token-guarded loopback
server, :mod:`.serve` the observer that serves a live run, :mod:`.cli` the
commands; the page is in ``static/``.
"""
