"""The grid-cell network (x, y, θ continuous attractor) of ../shared/papers/003_f315cfbc06222fac.txt."""
