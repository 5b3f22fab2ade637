"""The condition language (behaviours/conditions.py): parsed and type-checked at load, never
eval'ed, bounded; run-time problems are reasons, not exceptions."""

from __future__ import annotations

from typing import Any

import pytest
import yaml

from behaviours.conditions import (
    MAX_CHARS,
    EvalError,
    ExpressionError,
    holds,
    parse_condition,
    parse_script,
    run_script,
)
from crux.yaml_source import Loader, inside

BOARD: dict[str, Any] = {
    "attempts": 2,
    "holding": True,
    "part": "brick",
    "force": 4.5,
    "/objects/brick/pose": (0.1, 0.2, 0.3),
}


def read(key: str) -> Any:
    return BOARD[key]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("{attempts} < 3", True),
        ("{attempts} < 3 && !{holding}", False),
        ("not {holding} or {attempts} >= 2", True),
        ("{part} == 'brick' && {part} != \"peg\"", True),
        ("({attempts} + 1) * 2 == 6", True),
        ("-{attempts} < -1", True),
        ("{ attempts } % 2 == 0", True),
        ("{force} / 2 > 2.2 && {force} - 0.5 == 4", True),
        ("{attempts} == 2.0", True),  # numbers compare by value
        ("{holding} == 1", False),  # a boolean is not a number
        ("{part} + 's' == 'bricks'", True),
        ("{attempts} > 5 || {missing} == 1", False),  # `||` evaluates the right side
        ("{attempts} < 5 || {missing} == 1", True),  # and short-circuits, as BT.CPP
        ("!({attempts} == 3)", True),
        ("true && !false", True),
    ],
)
def test_conditions_evaluate(text: str, expected: bool) -> None:
    if "missing" in text and not expected:
        with pytest.raises(EvalError, match="blackboard key 'missing' is not set"):
            holds(parse_condition(text), read)
        return
    assert holds(parse_condition(text), read) is expected


@pytest.mark.parametrize(
    ("text", "offset", "message"),
    [
        ("{attempts} <", 12, "expected a value, found the end"),
        ("{attempts} < 3 < 4", 15, "comparisons do not chain"),
        ("attempts < 3", 0, "unknown name 'attempts': a blackboard key is written {attempts}"),
        ("1 + 'a' == 2", 2, "'+' mixes a number and a string"),
        ("{a} = 1", 4, "'=' assigns; a condition compares with '=='"),
        ("{a} + 1", 0, "a condition must be true or false, this is a number"),
        ("'a' == 1", 4, "'==' compares a string with a number: always false"),
        ("{a} && 3", 7, "'&&' needs a bool, not a number"),
        ("-'x' == 1", 1, "'-' needs a number, not a string"),
        ("{a}.x == 1", 3, "unexpected character '.'"),
        ("{a}[0] == 1", 3, "unexpected character '['"),
        ("__import__('os')", 0, "unknown name '__import__'"),
        ("{a b} == 1", 0, "unexpected character '{' (a blackboard key is written {key})"),
        ("({a} == 1", 9, "expected ')' to close the '(' at character 1, found the end"),
        ("{a} == 1)", 8, "unexpected ')' after the condition"),
        ("", 0, "empty condition"),
        ("(" * 40 + "1", 33, "nested deeper than 32 levels"),
        ("1" + " + 1" * 70 + " == 2", 258, "more than 64 operators deep"),
    ],
)
def test_condition_errors_point_at_the_character(text: str, offset: int, message: str) -> None:
    with pytest.raises(ExpressionError) as err:
        parse_condition(text)
    assert message in err.value.message
    assert err.value.offset == offset


def test_condition_size_is_bounded() -> None:
    with pytest.raises(ExpressionError, match=f"at most {MAX_CHARS}"):
        parse_condition("{a} == 1 && " * 100 + "true")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{missing} < 3", "blackboard key 'missing' is not set"),
        ("{part} < 3", "'<' cannot combine 'brick' and 3"),
        ("{/objects/brick/pose} == 1", "holds a tuple, not a boolean, number or string"),
        ("{attempts} / 0 == 1", "'/' by zero"),
        ("{attempts}", "the condition is 2, not true or false"),
        ("!{part}", "'!' needs true or false, got 'brick'"),
    ],
)
def test_run_time_problems_are_eval_errors(text: str, message: str) -> None:
    with pytest.raises(EvalError, match=message.replace("(", r"\(").replace(")", r"\)")):
        holds(parse_condition(text), read)


def test_reads_lists_each_key_once() -> None:
    node = parse_condition("{a} < {b} && {a} > 0 || {/objects/brick/pose} == 1")
    assert node.reads() == ["a", "b", "/objects/brick/pose"]


def test_script_assigns_in_order() -> None:
    """gtest_preconditions.cpp's scripts: `A:=1; B:=1; C:=3`, here with keys in braces."""
    board: dict[str, Any] = {"n": 1}

    def write(key: str, value: Any) -> None:
        board[key] = value

    run_script(
        parse_script("{n} += 2; {done} := {n} >= 3; {n} = {n} * 2; {tag} := 'x'"),
        board.__getitem__,
        write,
    )
    assert board == {"n": 6, "done": True, "tag": "x"}
    with pytest.raises(EvalError, match="'other' is not set \\(create it with :=\\)"):
        run_script(parse_script("{other} = 1"), board.__getitem__, write)


@pytest.mark.parametrize(
    ("text", "offset", "message"),
    [
        ("n := 1", 0, "a statement starts with a {key}"),
        ("{n} == 1", 4, "expected one of :=, =, +=, -=, *=, /= after {n}"),
        ("{n} := 1 {m} := 2", 9, "unexpected {m} after the statement"),
        ("{n} -= 'a'", 7, "'-' needs a number, not a string"),
        ("", 0, "empty script"),
    ],
)
def test_script_errors(text: str, offset: int, message: str) -> None:
    with pytest.raises(ExpressionError) as err:
        parse_script(text)
    assert message in err.value.message
    assert err.value.offset == offset


@pytest.mark.parametrize(
    ("text", "offset", "column"),
    [
        ('a: "{x} <"', 4, 9),  # quoted: past the quote
        ("a: 3 < {x}", 2, 6),  # plain
        ("a: 'it''s {x}'", 3, 4),  # an escape: the value is not the text, the scalar's mark
        ('a: "caf\\u00e9 < {x}"', 2, 4),  # likewise
    ],
)
def test_inside_points_into_the_scalar(text: str, offset: int, column: int) -> None:
    """An expression's error is reported at its own column when the file holds it as is."""
    node = yaml.compose(text, Loader=Loader).value[0][1]
    assert inside(node, offset).column + 1 == column
