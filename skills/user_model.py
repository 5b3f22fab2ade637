"""The base of every model that validates what a user wrote: numbers are numbers, and finite.

Tree params (leaf and construct configs), task specs with their variants' overlays, the
safety envelope and sweep specs all derive from `UserModel`, so these rules hold once for
every field, nested in tuples, lists, dicts and unions:

- A boolean is never a number. YAML 1.1 reads `yes`, `no`, `on`, `off`, `true`, `false` as
  booleans, and pydantic's lax mode would take True as 1 for an int or a float.
- A number is never a string: pydantic's lax mode reads `"1e9"` or `!!str 60` as a number, so
  a quoted value would pass where the user meant text, or typed a value by mistake.
- A boolean is only `true` or `false` (YAML's booleans): lax mode would take `1`, `"yes"` or
  `"off"` as one, so `fixture: 1` read as True.
- Every float is finite (no `.nan`, `.inf`, `1e999`): a field that means "unbounded" says so
  with `Field(allow_inf_nan=True)`. Untyped values (`Any`, `object`) are checked too.

Lax coercion otherwise stays (an int where a float is expected, numpy scalars from code).
`Quaternion` is the type of every user-written rotation: it must have a direction, and it is
normalised.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, GetCoreSchemaHandler
from pydantic_core import CoreSchema, PydanticCustomError, core_schema

MIN_QUAT_NORM = 1e-6  # below this a quaternion is a typo (all zeros), not a rotation
# a quaternion whose norm is this close to 1 is a unit one written to a few decimals (the
# demonstrations' waypoints: 6); renormalising it would move every target by ~1e-7 and, through
# contact, change the forces and errors of a replayed trial
UNIT_TOLERANCE = 1e-5


def _number(value: Any) -> Any:
    """A number as written: neither a boolean nor text (lax mode would convert both)."""
    if isinstance(value, bool):
        raise PydanticCustomError(
            "bool_not_number",
            "Input should be a number, not a boolean (YAML reads yes/no/on/off/true/false "
            "as booleans)",
        )
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return value  # not numeric text: pydantic says it is not a number
        raise PydanticCustomError(
            "str_not_number", "Input should be a number, not a string: write it unquoted"
        )
    return value


def _boolean(value: Any) -> Any:
    """Only `true` / `false` (and numpy's bool from code): not 1, 0 or the text "yes"."""
    if isinstance(value, bool | np.bool_):
        return value
    raise PydanticCustomError(
        "bool_type", "Input should be true or false (a YAML boolean), not a number or a string"
    )


def _finite_data(value: Any) -> Any:
    """An untyped value with every float in it finite."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, float) and not math.isfinite(item):
            raise PydanticCustomError("finite_number", "Input should be a finite number")
        if isinstance(item, dict):
            stack.extend(item.values())
        elif isinstance(item, list | tuple):
            stack.extend(item)
    return value


_GUARDS = {"int": _number, "float": _number, "bool": _boolean, "any": _finite_data}
_DATA_KEYS = ("default", "expected", "metadata", "serialization", "config", "cls", "ref")


def _guard(schema: Any) -> Any:
    """`schema` with every int/float schema refusing booleans and strings, every bool schema
    taking booleans only and every `any` checked for finite floats; idempotent (a nested
    model's schema may already be guarded)."""
    if isinstance(schema, list):
        return [_guard(s) for s in schema]
    if isinstance(schema, tuple):
        return tuple(_guard(s) for s in schema)
    if not isinstance(schema, dict):
        return schema
    kind = schema.get("type")
    if not isinstance(kind, str):  # a mapping of schemas: model fields, union choices
        for key, value in schema.items():
            schema[key] = _guard(value)
        return schema
    if kind in _GUARDS:
        return core_schema.no_info_before_validator_function(_GUARDS[kind], schema)
    if kind == "function-before" and schema["function"].get("function") in _GUARDS.values():
        return schema
    for key, value in schema.items():
        if key not in _DATA_KEYS:  # values (defaults, literals, config), not schemas
            schema[key] = _guard(value)
    return schema


class UserModel(BaseModel):
    """Base of models of user-written data: unknown keys are errors, values immutable,
    numbers are not booleans or strings, booleans are true/false, floats are finite (see
    the module docstring)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @classmethod
    def __get_pydantic_core_schema__(
        cls, source: type[BaseModel], handler: GetCoreSchemaHandler
    ) -> CoreSchema:
        return _guard(handler(source))


def _direction(q: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    norm = math.sqrt(sum(c * c for c in q))
    if norm < MIN_QUAT_NORM:
        raise ValueError(
            f"quaternion {list(q)} has no direction (norm {norm:.3g}): write a unit "
            "quaternion (w, x, y, z), e.g. [1, 0, 0, 0] for no rotation"
        )
    if abs(norm - 1.0) <= UNIT_TOLERANCE:
        return q  # unit as written (to 6 decimals): kept bit for bit, so trials replay the same
    w, x, y, z = (c / norm for c in q)
    return (w, x, y, z)


Quaternion = Annotated[tuple[float, float, float, float], AfterValidator(_direction)]
"""A rotation (w, x, y, z) as a user writes it: finite, not all zeros, returned normalised
(left as written when it is a unit quaternion to within rounding)."""
