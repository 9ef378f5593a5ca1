"""The grid-cell network (x, y, θ continuous attractor) of ../shared/papers/003_f315cfbc06222fac.txt."""
from . import grid_cells  # noqa: F401  (registers entorhinal.grid_cells)
