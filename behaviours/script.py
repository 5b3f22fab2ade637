"""Leaves of the condition language (behaviours/conditions.py): BT.CPP's ScriptCondition
and Script. The text is parsed and type-checked when the tree loads (a config validator),
so a typo is a load-time error at its column, never a run-time surprise."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Annotated, Any

from py_trees.common import Status
from pydantic import AfterValidator, Field
from pydantic_core import PydanticCustomError

from behaviours.conditions import (
    MAX_CHARS,
    EvalError,
    ExpressionError,
    Node,
    Value,
    holds,
    parse_condition,
    parse_script,
    run_script,
)
from behaviours.context import RunContext
from behaviours.leaf import Leaf, LeafConfig
from behaviours.ports import Input, Output, Port
from behaviours.registry import leaf


def _checked(parse: Callable[[str], Any]) -> Callable[[str], str]:
    """A validator that parses the text; an error carries its 0-based `offset` in the
    text, so the compiler can point at the column inside the YAML scalar."""

    def check(text: str) -> str:
        try:
            parse(text)
        except ExpressionError as err:
            raise PydanticCustomError(
                "expression",
                "{message} (at character {position})",
                {"message": err.message, "position": err.offset + 1, "offset": err.offset},
            ) from None
        return text

    return check


ConditionText = Annotated[
    str,
    Field(min_length=1, max_length=MAX_CHARS, description="a condition, e.g. {attempts} < 3"),
    AfterValidator(_checked(parse_condition)),
]
ScriptText = Annotated[
    str,
    Field(min_length=1, max_length=MAX_CHARS, description="statements, e.g. {n} := {n} + 1"),
    AfterValidator(_checked(parse_script)),
]


class ScriptConditionConfig(LeafConfig):
    code: ConditionText


def shown(node: Node, read: Callable[[str], Any]) -> str:
    """The values of the keys a condition read, for a failure reason."""
    parts = []
    for key in node.reads():
        try:
            parts.append(f"{{{key}}} = {read(key)!r}")
        except KeyError:
            parts.append(f"{{{key}}} not set")
    return ", ".join(parts)


def _fixed(port: Port) -> Port:
    return replace(port, remappable=False)


def _output(key: str) -> Port:
    return Output(key, key)


@leaf("script_condition")
class ScriptCondition(Leaf[ScriptConditionConfig]):
    """SUCCESS if the condition holds on the blackboard, FAILURE (saying why) if not."""

    Config = ScriptConditionConfig

    @classmethod
    def ports_of(cls, config: LeafConfig) -> tuple[Port, ...]:
        """An input per key the condition reads (its keys are in its text: not remappable)."""
        assert isinstance(config, ScriptConditionConfig)
        return tuple(_fixed(Input(k, k)) for k in parse_condition(config.code).reads())

    def __init__(self, name: str, config: ScriptConditionConfig, context: RunContext) -> None:
        super().__init__(name, config, context)
        self.condition = parse_condition(config.code)

    def update(self) -> Status:
        try:
            ok = holds(self.condition, self.read)
        except EvalError as err:
            return self.fail(f"'{self.config.code}': {err}")
        if ok:
            return Status.SUCCESS
        values = shown(self.condition, self.read)
        return self.fail(f"'{self.config.code}' is false" + (f" ({values})" if values else ""))


class ScriptConfig(LeafConfig):
    code: ScriptText


@leaf("script")
class Script(Leaf[ScriptConfig]):
    """Run the assignments on the blackboard and succeed; FAILURE if one cannot run (the
    statements before it have been written)."""

    Config = ScriptConfig

    @classmethod
    def ports_of(cls, config: LeafConfig) -> tuple[Port, ...]:
        """An input per key read before the script writes it, an output per key written."""
        assert isinstance(config, ScriptConfig)
        reads: list[str] = []
        writes: list[str] = []
        for statement in parse_script(config.code):
            reads += [k for k in statement.expr.reads() if k not in writes and k not in reads]
            writes += [statement.key] if statement.key not in writes else []
        return tuple(_fixed(p) for p in [*(Input(k, k) for k in reads), *map(_output, writes)])

    def __init__(self, name: str, config: ScriptConfig, context: RunContext) -> None:
        super().__init__(name, config, context)
        self.statements = parse_script(config.code)

    def update(self) -> Status:
        def write(key: str, value: Value) -> None:
            self.write(key, value)

        try:
            run_script(self.statements, self.read, write)
        except EvalError as err:
            return self.fail(f"'{self.config.code}': {err}")
        return Status.SUCCESS
