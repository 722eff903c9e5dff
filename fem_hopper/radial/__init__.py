"""Radial similarity solutions in a vertical right cone (paper Section 3)."""

from .collocation import *  # noqa: F401,F403
from .collocation import __all__  # noqa: F401
