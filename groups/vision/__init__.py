"""The visual front end shared by the reference models."""
