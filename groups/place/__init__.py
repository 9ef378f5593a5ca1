"""Place cells: Pr, Ph, PrPh, EC-DG and their context / bag-of-words variants."""
from . import bow, context, ec, ph, pr, prph, signals  # noqa: F401  (imports register the types)
