"""A small, safe expression language over blackboard values (BT.CPP's scripts, made smaller).

A condition such as `{attempts} < 3 && !{holding}` is parsed and type-checked when the tree
loads; nothing is ever handed to `eval`, and there is no attribute access, indexing or
function call: the only names are blackboard keys written `{key}` (`{/objects/brick/pose}`;
the braces keep `/` in a key apart from division). A hand-written parser: the language has
twenty tokens, errors must name the column, and the size must be bounded, which a parser
library would need as much code to wrap as this takes to write.

    expression  := or
    or          := and (("||" | "or") and)*
    and         := not (("&&" | "and") not)*
    not         := ("!" | "not") not | comparison
    comparison  := sum (("==" | "!=" | "<" | "<=" | ">" | ">=") sum)?
    sum         := product (("+" | "-") product)*
    product     := unary (("*" | "/" | "%") unary)*
    unary       := "-" unary | atom
    atom        := NUMBER | STRING | "true" | "false" | "{" KEY "}" | "(" expression ")"

A script (`script` leaf, BT.CPP's Script) is statements separated by `;`, each
`{key} := expression` (write), `{key} = expression` (the key must exist) or `+=`, `-=`,
`*=`, `/=`. Values are booleans, numbers and strings; a blackboard value of another type,
a missing key, a wrong operand type or a division by zero is an `EvalError` at run time,
which the leaves turn into FAILURE with the reason.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, TypeVar

MAX_CHARS = 1000  # a condition is one line of logic, not a program
MAX_DEPTH = 32  # nesting of parentheses and unary operators
MAX_OPERATORS = 64  # operators on the way from the root to a value (bounds the evaluation)

Type = Literal["bool", "number", "string", "any"]  # "any": a blackboard value, known at run time
Value = bool | int | float | str
Read = Callable[[str], object]  # blackboard lookup; raises KeyError when the key is not set

KEY = r"/?[A-Za-z_][A-Za-z0-9_]*(?:/[A-Za-z_][A-Za-z0-9_]*)*"
_TOKEN = re.compile(
    r"(?P<space>\s+)"
    rf"|(?P<key>\{{\s*(?P<name>{KEY})\s*\}})"
    r"|(?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)"
    r"|(?P<string>'[^'\\]*'|\"[^\"\\]*\")"
    r"|(?P<word>[A-Za-z_][A-Za-z0-9_]*)"
    r"|(?P<op>:=|\+=|-=|\*=|/=|==|!=|<=|>=|&&|\|\||[-+*/%<>!()=;])"
)
_WORDS = {"and": "&&", "or": "||", "not": "!", "true": "true", "false": "false"}
_ASSIGN = (":=", "=", "+=", "-=", "*=", "/=")


class ExpressionError(ValueError):
    """A load-time error in an expression; `offset` is the 0-based character it points at."""

    def __init__(self, message: str, offset: int) -> None:
        super().__init__(message)
        self.message = message
        self.offset = offset


class EvalError(Exception):
    """A run-time failure (a missing key, a value of the wrong type): the leaf's reason."""


@dataclass(frozen=True)
class Token:
    kind: Literal["key", "number", "string", "word", "op", "end"]
    text: str
    offset: int


@dataclass(frozen=True)
class Node:
    """One node of the syntax tree: an operator with operands, or a leaf value."""

    op: str  # "lit", "key", or an operator ("+", "&&", "neg", "!", ...)
    offset: int
    type: Type
    args: tuple[Node, ...] = ()
    value: Value | None = None  # a literal's value, a key's name
    depth: int = 0  # operators from here down to the deepest value

    def reads(self) -> list[str]:
        """Blackboard keys this expression reads, in order of first use."""
        found = [str(self.value)] if self.op == "key" else []
        for arg in self.args:
            found += [k for k in arg.reads() if k not in found]
        return found


@dataclass(frozen=True)
class Statement:
    key: str
    op: str  # one of _ASSIGN
    expr: Node  # a compound assignment's whole right side: `{n} + x` for `{n} += x`


def tokens(text: str) -> list[Token]:
    """Split `text` into tokens; an unknown character is an error at its column."""
    if len(text) > MAX_CHARS:
        raise ExpressionError(f"expression is {len(text)} characters, at most {MAX_CHARS}", 0)
    found: list[Token] = []
    at = 0
    while at < len(text):
        m = _TOKEN.match(text, at)
        if m is None:
            hint = " (a blackboard key is written {key})" if text[at] in "{}" else ""
            raise ExpressionError(f"unexpected character {text[at]!r}{hint}", at)
        kind = m.lastgroup
        if kind != "space":
            value = m.group("name") if kind == "key" else m.group()
            assert kind in ("key", "number", "string", "word", "op")
            found.append(Token(kind, value, at))  # type: ignore[arg-type]
        at = m.end()
    found.append(Token("end", "", len(text)))
    return found


class _Parser:
    def __init__(self, text: str) -> None:
        self.tokens = tokens(text)
        self.at = 0
        self.depth = 0

    @property
    def token(self) -> Token:
        return self.tokens[self.at]

    def op(self) -> str:
        """The current token as an operator ('' if it is none); `and`/`or`/`not` included."""
        t = self.token
        if t.kind == "op":
            return t.text
        if t.kind == "word" and t.text in ("and", "or", "not"):
            return _WORDS[t.text]
        return ""

    def take(self) -> Token:
        t = self.token
        self.at += 1
        return t

    def expect_end(self, what: str) -> None:
        t = self.token
        if t.kind != "end":
            raise ExpressionError(f"unexpected {_shown(t)} after {what}", t.offset)

    def expression(self) -> Node:
        return self.binary(0)

    # precedence levels, lowest first; comparisons do not chain
    LEVELS: tuple[tuple[str, ...], ...] = (
        ("||",),
        ("&&",),
        ("==", "!=", "<", "<=", ">", ">="),
        ("+", "-"),
        ("*", "/", "%"),
    )

    def binary(self, level: int) -> Node:
        if level == len(self.LEVELS):
            return self.unary()
        if level == 2 and self.op() == "!":  # looser than comparisons: `!{a} == 1` is `!({a} == 1)`
            return self.nested(lambda: self.prefix("!", lambda: self.binary(2)))
        left = self.binary(level + 1)
        while self.op() in self.LEVELS[level]:
            t = self.take()
            right = self.binary(level + 1)
            left = combine(_WORDS.get(t.text, t.text), left, right, t.offset)
            if level == 2 and self.op() in self.LEVELS[2]:
                raise ExpressionError(
                    "comparisons do not chain: join them with &&", self.token.offset
                )
        return left

    def nested(self, parse: Callable[[], Node]) -> Node:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ExpressionError(f"nested deeper than {MAX_DEPTH} levels", self.token.offset)
        node = parse()
        self.depth -= 1
        return node

    def prefix(self, op: str, operand: Callable[[], Node]) -> Node:
        t = self.take()
        arg = operand()
        return combine("neg" if op == "-" else "!", arg, None, t.offset)

    def unary(self) -> Node:
        if self.op() == "-":
            return self.nested(lambda: self.prefix("-", self.unary))
        return self.atom()

    def atom(self) -> Node:
        t = self.token
        if t.kind == "number":
            self.take()
            number = float(t.text) if any(c in t.text for c in ".eE") else int(t.text)
            if not math.isfinite(number):
                raise ExpressionError(f"number {t.text} is not finite", t.offset)
            return Node("lit", t.offset, "number", value=number)
        if t.kind == "string":
            self.take()
            return Node("lit", t.offset, "string", value=t.text[1:-1])
        if t.kind == "key":
            self.take()
            return Node("key", t.offset, "any", value=t.text)
        if t.kind == "word" and t.text in ("true", "false"):
            self.take()
            return Node("lit", t.offset, "bool", value=t.text == "true")
        if t.kind == "word":
            raise ExpressionError(
                f"unknown name {t.text!r}: a blackboard key is written {{{t.text}}}, "
                "a string in quotes",
                t.offset,
            )
        if t.text == "(":
            self.take()
            node = self.nested(self.expression)
            if self.token.text != ")":
                raise ExpressionError(
                    f"expected ')' to close the '(' at character {t.offset + 1}, "
                    f"found {_shown(self.token)}",
                    self.token.offset,
                )
            self.take()
            return node
        raise ExpressionError(f"expected a value, found {_shown(t)}", t.offset)


def _shown(t: Token) -> str:
    if t.kind == "end":
        return "the end"
    return f"{{{t.text}}}" if t.kind == "key" else repr(t.text)


_NUMERIC = ("-", "*", "/", "%")
_ORDER = ("<", "<=", ">", ">=")


def combine(op: str, left: Node, right: Node | None, offset: int) -> Node:
    """Type-check one operator application and build its node (load-time errors here)."""
    depth = 1 + max(left.depth, right.depth if right is not None else 0)
    if depth > MAX_OPERATORS:
        raise ExpressionError(f"more than {MAX_OPERATORS} operators deep: split it", offset)

    def need(node: Node, *allowed: Type) -> None:
        if node.type != "any" and node.type not in allowed:
            wanted = " or ".join(allowed)
            raise ExpressionError(
                f"'{_OP_TEXT.get(op, op)}' needs a {wanted}, not a {node.type}", node.offset
            )

    if right is None:
        need(left, "number" if op == "neg" else "bool")
        return Node(op, offset, "number" if op == "neg" else "bool", (left,), depth=depth)
    args = (left, right)
    if op in ("&&", "||"):
        need(left, "bool")
        need(right, "bool")
        return Node(op, offset, "bool", args, depth=depth)
    if op in ("==", "!="):
        known = {left.type, right.type} - {"any"}
        if len(known) == 2:
            raise ExpressionError(
                f"'{op}' compares a {left.type} with a {right.type}: always "
                f"{'false' if op == '==' else 'true'}",
                offset,
            )
        return Node(op, offset, "bool", args, depth=depth)
    if op in _ORDER or op == "+":
        need(left, "number", "string")
        need(right, "number", "string")
        known = {left.type, right.type} - {"any"}
        if len(known) == 2:
            raise ExpressionError(f"'{op}' mixes a {left.type} and a {right.type}", offset)
        if op in _ORDER:
            return Node(op, offset, "bool", args, depth=depth)
        return Node(op, offset, known.pop() if known else "any", args, depth=depth)
    assert op in _NUMERIC
    need(left, "number")
    need(right, "number")
    return Node(op, offset, "number", args, depth=depth)


_OP_TEXT = {"neg": "-"}


def parse_condition(text: str) -> Node:
    """Parse a condition; it must be a boolean (or a blackboard value, checked at run time)."""
    parser = _Parser(text)
    if parser.token.kind == "end":
        raise ExpressionError("empty condition", 0)
    node = parser.expression()
    if parser.op() in _ASSIGN:
        raise ExpressionError(
            f"'{parser.token.text}' assigns; a condition compares with '=='", parser.token.offset
        )
    parser.expect_end("the condition")
    if node.type not in ("bool", "any"):
        raise ExpressionError(f"a condition must be true or false, this is a {node.type}", 0)
    return node


def parse_script(text: str) -> tuple[Statement, ...]:
    """Parse `{key} := expr; ...`; at least one statement."""
    parser = _Parser(text)
    found: list[Statement] = []
    while parser.token.kind != "end":
        t = parser.token
        if t.kind != "key":
            raise ExpressionError(f"a statement starts with a {{key}}, found {_shown(t)}", t.offset)
        parser.take()
        op = parser.token
        if op.text not in _ASSIGN:
            raise ExpressionError(
                f"expected one of {', '.join(_ASSIGN)} after {{{t.text}}}, found {_shown(op)}",
                op.offset,
            )
        parser.take()
        expr = parser.expression()
        if op.text not in (":=", "="):  # `{n} += x` is `{n} := {n} + x`, checked as such
            expr = combine(op.text[0], Node("key", t.offset, "any", value=t.text), expr, op.offset)
        found.append(Statement(t.text, op.text, expr))
        if parser.token.text == ";":
            parser.take()
        else:
            parser.expect_end("the statement")
    if not found:
        raise ExpressionError("empty script", 0)
    return tuple(found)


# -- evaluation -----------------------------------------------------------------------------


def _kind(value: object) -> Type | None:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int | float):
        return "number"
    if isinstance(value, str):
        return "string"
    return None


def evaluate(node: Node, read: Read) -> Value:
    """The value of `node` with blackboard values from `read`; EvalError when it cannot be."""
    if node.op == "lit":
        assert node.value is not None
        return node.value
    if node.op == "key":
        key = str(node.value)
        try:
            value = read(key)
        except KeyError:
            raise EvalError(f"blackboard key '{key}' is not set") from None
        if not isinstance(value, bool | int | float | str):  # _kind(value) is None
            shown = type(value).__name__
            raise EvalError(f"{{{key}}} holds a {shown}, not a boolean, number or string")
        return value
    if node.op in ("&&", "||"):  # short-circuit, as BT.CPP
        left = _typed(node.args[0], read, "bool", node.op)
        if left == (node.op == "||"):
            return left
        return _typed(node.args[1], read, "bool", node.op)
    if node.op == "!":
        return not _typed(node.args[0], read, "bool", "!")
    if node.op == "neg":
        return -_number(node.args[0], read, "-")
    a, b = (evaluate(arg, read) for arg in node.args)
    if node.op in ("==", "!="):
        same = _kind(a) == _kind(b) and a == b
        return same if node.op == "==" else not same
    if node.op in _ORDER or node.op == "+":
        ka, kb = _kind(a), _kind(b)
        if ka != kb or ka == "bool":
            raise EvalError(f"'{node.op}' cannot combine {a!r} and {b!r}")
        if isinstance(a, str) and isinstance(b, str):
            return _combine(node.op, a, b)
        return _combine(node.op, _checked(a, node.op), _checked(b, node.op))  # two numbers
    x = _checked(a, node.op)
    y = _checked(b, node.op)
    if node.op == "-":
        return x - y
    if node.op == "*":
        return x * y
    if y == 0:
        raise EvalError(f"'{node.op}' by zero")
    return x / y if node.op == "/" else x % y


Same = TypeVar("Same", str, float)  # both operands strings, or both numbers


def _combine(op: str, a: Same, b: Same) -> Value:
    """`+` or an order comparison of two values of one kind."""
    if op == "+":
        return a + b
    return {"<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b}[op]


def _checked(value: Value, op: str) -> int | float:
    if isinstance(value, bool) or not isinstance(value, int | float):  # not a "number"
        raise EvalError(f"'{_OP_TEXT.get(op, op)}' needs a number, got {value!r}")
    return value


def _number(node: Node, read: Read, op: str) -> int | float:
    return _checked(evaluate(node, read), op)


def _typed(node: Node, read: Read, want: Type, op: str) -> bool:
    value = evaluate(node, read)
    if _kind(value) != want:
        raise EvalError(f"'{op}' needs true or false, got {value!r}")
    return bool(value)


def holds(node: Node, read: Read) -> bool:
    """A condition's truth; a value that is not a boolean is an EvalError."""
    value = evaluate(node, read)
    if not isinstance(value, bool):
        raise EvalError(f"the condition is {value!r}, not true or false")
    return value


def run_script(
    statements: tuple[Statement, ...], read: Read, write: Callable[[str, Value], None]
) -> None:
    """Run the statements in order; a compound assignment reads the key (it must be set)."""
    for s in statements:
        if s.op == "=":
            try:
                read(s.key)
            except KeyError:
                raise EvalError(
                    f"blackboard key '{s.key}' is not set (create it with :=)"
                ) from None
        write(s.key, evaluate(s.expr, read))
