"""Declarative option schemas: each solver lists its scene options here-style.

An :class:`Option` names a key's type, default, allowed range and meaning; the scene
validator and ``fem-hopper run --help`` read them, so a solver adds a setting by
declaring it once, next to the code that uses it.
"""

from dataclasses import dataclass
from typing import Any, Callable, Optional

__all__ = ["Option"]


@dataclass(frozen=True)
class Option:
    """One scene key.

    Attributes:
        type: ``int``, ``float``, ``str``, ``bool``, ``list`` or ``dict``.
        default: value used when the scene omits the key (``None``: no default).
        doc: one line for the help text.
        check: optional predicate; ``False`` makes the value invalid.
        choices: optional tuple of allowed values.
        requirement: words for the error message when ``check`` fails.
    """

    type: type
    default: Any
    doc: str
    check: Optional[Callable[[Any], bool]] = None
    choices: Optional[tuple] = None
    requirement: str = ""
