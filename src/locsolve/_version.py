"""The version of locsolve (one definition: the package, pyproject and result files read it)."""

__version__ = "0.1.0"
