"""The minicolumn network (HTM-derived) of ../shared/papers/003_f315cfbc06222fac.txt."""
from . import minicolumns  # noqa: F401  (registers neocortex.minicolumns)
