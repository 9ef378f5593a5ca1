"""The visual front end shared by the reference models."""
from . import focus, gist, gradient, logpolar, pcnn, sift_bow, slsbh, templates  # noqa: F401  (imports register the types)
