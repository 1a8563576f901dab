"""The version of the armlab package (the compiled core must report the same)."""

__version__ = "0.1.0"
