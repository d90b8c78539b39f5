"""Typed reading of composed YAML nodes, with the node's mark on every error.

The loader never lets PyYAML construct Python objects from a whole document: it composes the
node graph (``yaml.compose``) and reads each value through a :class:`Reader`, which checks the
type and raises the matching :mod:`locsolve.errors` class with the file, 1-based line and
column, and the field path of the offending node.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any, NoReturn

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from locsolve import errors

_STR = "tag:yaml.org,2002:str"
_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_BOOL = "tag:yaml.org,2002:bool"
_NULL = "tag:yaml.org,2002:null"
_STANDARD_SCALARS = {_STR, _INT, _FLOAT, _BOOL, _NULL, "tag:yaml.org,2002:timestamp"}


def kind(node: Node) -> str:
    """What a node is, in words, for error messages."""
    if isinstance(node, MappingNode):
        return "a mapping"
    if isinstance(node, SequenceNode):
        return "a list"
    if node.tag == _NULL:
        return "nothing (null)"
    if node.tag == _BOOL:
        return f"a boolean ({node.value})"
    if node.tag in (_INT, _FLOAT):
        return f"a number ({short(node)})"
    if node.tag == _STR:
        return f"a string ({short(node)!r})"
    return f"a value tagged {node.tag}"


class Reader:
    """Reads nodes of one document; ``path`` is the file name used in errors."""

    def __init__(self, path: str) -> None:
        self.path = path
        self._constructor = yaml.constructor.SafeConstructor()

    # --- errors ---------------------------------------------------------------------

    def fail(self, cls: type[errors.ProblemError], node: Node | None, field: str | None,
             message: str) -> NoReturn:
        line = column = None
        if node is not None:
            line, column = node.start_mark.line + 1, node.start_mark.column + 1
        raise cls(message, path=self.path, line=line, column=column, field=field)

    def where(self, node: Node) -> str:
        return f"line {node.start_mark.line + 1}"

    # --- containers -----------------------------------------------------------------

    def mapping(self, node: Node, field: str, *, allowed: Iterable[str] | None = None,
                required: Iterable[str] = ()) -> dict[str, tuple[Node, Node]]:
        """Key text -> (key node, value node); checks unknown, duplicate and missing keys.

        ``allowed=None`` accepts any key (e.g. point labels of ``anchors``).
        """
        if not isinstance(node, MappingNode):
            self.fail(errors.WrongTypeError, node, field, f"expected a mapping, got {kind(node)}")
        out: dict[str, tuple[Node, Node]] = {}
        allowed_set = None if allowed is None else list(allowed)
        for key_node, value_node in node.value:
            if not isinstance(key_node, ScalarNode) or key_node.tag == _NULL:
                self.fail(errors.WrongTypeError, key_node, field,
                          f"keys must be plain words, got {kind(key_node)}")
            key = str(key_node.value)
            sub = join(field, key)
            if key in out:
                self.fail(errors.DuplicateKeyError, key_node, sub,
                          f"key is given twice (first at {self.where(out[key][0])})")
            if allowed_set is not None and key not in allowed_set:
                self.fail(errors.UnknownKeyError, key_node, sub,
                          "unknown key; expected one of: " + ", ".join(allowed_set))
            out[key] = (key_node, value_node)
        for key in required:
            if key not in out:
                self.fail(errors.MissingKeyError, node, join(field, key), "required key is missing")
        return out

    def sequence(self, node: Node, field: str, *, length: int | None = None,
                 what: str = "a list") -> list[Node]:
        if not isinstance(node, SequenceNode):
            self.fail(errors.WrongTypeError, node, field, f"expected {what}, got {kind(node)}")
        if length is not None and len(node.value) != length:
            self.fail(errors.WrongTypeError, node, field,
                      f"expected {what}, got a list of {len(node.value)}")
        return list(node.value)

    def optional_section(self, node: Node | None) -> bool:
        """True when an optional section is given and not empty (``key:`` alone is absent)."""
        return node is not None and not (isinstance(node, ScalarNode) and node.tag == _NULL)

    # --- scalars --------------------------------------------------------------------

    def _construct(self, node: ScalarNode, field: str) -> Any:
        try:
            return self._constructor.construct_object(node, deep=True)
        except (ValueError, OverflowError):  # e.g. an integer of more than 4300 digits
            self.fail(errors.NonFiniteError, node, field, f"number too large: {short(node)}")

    def number(self, node: Node, field: str, *, minimum: float | None = None,
               positive: bool = False, negative_error: type[errors.ProblemError] | None = None
               ) -> float:
        """A finite float.  ``minimum``/``positive`` bound it; ``negative_error`` is the class
        raised for values below zero (default :class:`InvalidValueError`)."""
        value = self._float(node, field)
        if not math.isfinite(value):
            self.fail(errors.NonFiniteError, node, field, f"must be a finite number, got {short(node)}")
        if value < 0 and negative_error is not None:
            self.fail(negative_error, node, field, f"must not be negative, got {short(node)}")
        if positive and value <= 0:
            self.fail(errors.InvalidValueError, node, field, f"must be > 0, got {short(node)}")
        if minimum is not None and value < minimum:
            self.fail(errors.InvalidValueError, node, field, f"must be >= {minimum:g}, got {short(node)}")
        return value

    def _float(self, node: Node, field: str) -> float:
        if isinstance(node, ScalarNode):
            if node.tag == _FLOAT:
                # a plain decimal: Python reads it as PyYAML does, without its constructor's
                # cost (a snapshot has ~60); .inf, .nan, 1:30 and odd underscores fall through
                try:
                    return float(node.value)
                except ValueError:
                    pass
            if node.tag in (_INT, _FLOAT):
                try:
                    return float(self._construct(node, field))
                except OverflowError:
                    return math.inf
            if node.tag == _STR and not node.style:  # plain: None, or '' from libyaml
                # PyYAML (YAML 1.1) reads 1e-3 as a string; accept what Python reads as a number
                try:
                    return float(node.value)
                except ValueError:
                    pass
        self.fail(errors.WrongTypeError, node, field, f"expected a number, got {kind(node)}")

    def integer(self, node: Node, field: str, *, minimum: int | None = None) -> int:
        value: int | None = None
        if isinstance(node, ScalarNode):
            if node.tag == _INT:
                value = int(self._construct(node, field))
            else:
                as_float = math.nan
                if node.tag == _FLOAT:
                    as_float = float(self._construct(node, field))
                elif node.tag == _STR and not node.style:
                    try:
                        as_float = float(node.value)
                    except ValueError:
                        pass
                if math.isfinite(as_float) and as_float == int(as_float):
                    value = int(as_float)
        if value is None:
            self.fail(errors.WrongTypeError, node, field, f"expected a whole number, got {kind(node)}")
        if minimum is not None and value < minimum:
            self.fail(errors.InvalidValueError, node, field, f"must be >= {minimum}, got {short(node)}")
        return value

    def boolean(self, node: Node, field: str) -> bool:
        if isinstance(node, ScalarNode) and node.tag == _BOOL:
            return bool(self._construct(node, field))
        self.fail(errors.WrongTypeError, node, field, f"expected true or false, got {kind(node)}")

    def string(self, node: Node, field: str, *, nonempty: bool = False) -> str:
        """Text of any standard scalar except null (``name: 2016`` is the text '2016')."""
        if not isinstance(node, ScalarNode) or node.tag not in _STANDARD_SCALARS or node.tag == _NULL:
            self.fail(errors.WrongTypeError, node, field, f"expected text, got {kind(node)}")
        text = str(node.value)
        if nonempty and not text.strip():
            self.fail(errors.InvalidValueError, node, field, "must not be empty")
        return text

    def choice(self, node: Node, field: str, choices: Iterable[str]) -> str:
        options = list(choices)
        text = self.string(node, field)
        if text not in options:
            self.fail(errors.InvalidValueError, node, field,
                      f"expected one of {', '.join(options)}, got {text!r}")
        return text

    def label(self, node: Node, field: str) -> str:
        """A point label: text or a whole number (its text as written)."""
        if not isinstance(node, ScalarNode) or node.tag not in (_STR, _INT):
            self.fail(errors.WrongTypeError, node, field,
                      f"expected a point label, got {kind(node)}")
        text = str(node.value)
        if not text.strip():
            self.fail(errors.InvalidValueError, node, field, "a point label must not be empty")
        return text


def short(node: Node, limit: int = 24) -> str:
    """The node's text for messages, cut to ``limit`` characters."""
    text = str(node.value) if isinstance(node, ScalarNode) else kind(node)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def join(field: str, key: str | int) -> str:
    """Field path: join('distances', 2) -> 'distances[2]', join('solver', 'seed')."""
    if isinstance(key, int):
        return f"{field}[{key}]"
    return f"{field}.{key}" if field else key
