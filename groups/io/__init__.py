"""Sources: the synthetic panoramic world and loaders of the real datasets."""
from . import datasets, world  # noqa: F401
