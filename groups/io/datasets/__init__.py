"""Loaders of the real recorded datasets (read in place from neurosim.data.data_root())."""
