"""The one table between Crux's node types and BehaviorTree.CPP 4's built-in nodes.

`to_btcpp` gives a Crux node's BT.CPP form (its ID and attributes), or None when no BT.CPP
node says exactly what it does (a `parallel` with `decide: after_all`, a `guard`, a `timeout`
of a fraction of a millisecond): that node is written under its Crux name with its params as
ports, declared in the file's TreeNodesModel. `from_btcpp` reads a BT.CPP built-in back.
Attribute values are text: a string stays as it is, numbers and booleans are written as JSON
scalars, and lists, mappings and a string that would read back as something else are
`json:` + JSON (BT.CPP 4's own prefix for JSON values). Scripts differ in one thing: BT.CPP
names a blackboard entry bare (`n := n + 1`), Crux in braces (`{n} := {n} + 1`).
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from functools import cache
from typing import Annotated, Any

from pydantic import BaseModel, TypeAdapter, ValidationError

from behaviours.conditions import ExpressionError, tokens

JSON = "json:"
IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")

# Crux type -> BT.CPP ID, for the nodes without params that mean the same in both
SAME = {
    "sequence": "Sequence",
    "sequence_with_memory": "SequenceWithMemory",
    "reactive_sequence": "ReactiveSequence",
    "fallback": "Fallback",
    "reactive_fallback": "ReactiveFallback",
    "async_sequence": "AsyncSequence",
    "if_then_else": "IfThenElse",
    "while_do_else": "WhileDoElse",
    "inverter": "Inverter",
    "force_success": "ForceSuccess",
    "force_failure": "ForceFailure",
    "keep_running_until_failure": "KeepRunningUntilFailure",
    "succeed": "AlwaysSuccess",
}
MAX_SWITCH = 6  # BT.CPP has Switch2 .. Switch6


class NotMapped(ValueError):
    """A BT.CPP node or attribute that has no Crux counterpart; `hint` says what to do."""

    def __init__(self, message: str, hint: str = "") -> None:
        super().__init__(message)
        self.message, self.hint = message, hint


# -- values --------------------------------------------------------------------------------


def encode(value: Any) -> str:
    """An attribute's text for a param value (see the module docstring)."""
    if isinstance(value, str):
        return JSON + json.dumps(value) if _reads_as_other(value) else value
    if isinstance(value, bool | int | float):
        return json.dumps(value)
    return JSON + json.dumps(value, separators=(",", ":"))


def _reads_as_other(text: str) -> bool:
    if text.startswith(JSON) or unbraced(text) is not None:  # `{x}` reads a blackboard entry
        return True
    try:
        return not isinstance(json.loads(text), str)
    except ValueError:
        return False


def decode(text: str, accepts: Callable[[Any], bool] = lambda _v: True) -> Any:
    """The value of an attribute's text: `json:` JSON, else a JSON scalar that `accepts`
    takes (a number, a boolean), else the text itself. ValueError for bad `json:` text."""
    if text.startswith(JSON):
        try:
            return json.loads(text[len(JSON) :])
        except ValueError as err:
            raise NotMapped(f"{text!r} is not JSON after 'json:': {err}") from None
    try:
        typed = json.loads(text)
    except ValueError:
        return text
    return typed if not isinstance(typed, str) and accepts(typed) else text


@cache
def _adapter(model: type[BaseModel], name: str) -> TypeAdapter[Any]:
    info = model.model_fields[name]
    annotation: Any = info.annotation
    if not info.metadata:
        return TypeAdapter(annotation)
    return TypeAdapter(Annotated[annotation, *info.metadata])


def field_accepts(model: type[BaseModel], name: str) -> Callable[[Any], bool]:
    """Whether param `name` of `model` takes a value (typed decoding of attributes)."""
    if name not in model.model_fields:
        return lambda _v: True

    def accepts(value: Any) -> bool:
        try:
            _adapter(model, name).validate_python(value)
        except ValidationError:
            return False
        return True

    return accepts


def braced(key: str) -> str:
    """A blackboard key as BT.CPP writes an entry (`{key}`; Crux's leading '/' dropped)."""
    return "{" + key.lstrip("/") + "}"


def unbraced(text: str) -> str | None:
    """The key in `{key}`, None when `text` is not a key in braces."""
    inner = text.strip()
    if len(inner) > 2 and inner[0] == "{" and inner[-1] == "}":
        return inner[1:-1].lstrip("@")  # BT.CPP's `@` (the root blackboard): Crux has one
    return None


# -- scripts -----------------------------------------------------------------------------


def script_to_btcpp(text: str) -> str | None:
    """Crux condition or script text in BT.CPP's syntax (keys bare, `and` as `&&`), or
    None when a key is no BT.CPP name (`{gripper/width}`)."""
    out, at = [], 0
    words = {"and": "&&", "or": "||", "not": "!"}
    for t in tokens(text):
        if t.kind == "key":
            name = t.text.lstrip("/")
            if not IDENT.match(name):
                return None
            end = text.index("}", t.offset) + 1
            out += [text[at : t.offset], name]
            at = end
        elif t.kind == "word" and t.text in words:
            out += [text[at : t.offset], words[t.text]]
            at = t.offset + len(t.text)
    return "".join(out) + text[at:]


_BT_TOKEN = re.compile(
    r"(?P<space>\s+)|(?P<string>'[^']*'|\"[^\"]*\")"
    r"|(?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)"
    r"|(?P<name>@?[A-Za-z_][A-Za-z0-9_]*)"
    r"|(?P<op>:=|\+=|-=|\*=|/=|==|!=|<=|>=|&&|\|\||[-+*/%<>!=();])"
)


def script_from_btcpp(text: str) -> str:
    """BT.CPP script text in Crux's syntax: each entry name in braces. NotMapped for what
    Crux's language lacks (the ternary, bit operators, `..`)."""
    out, at = [], 0
    while at < len(text):
        m = _BT_TOKEN.match(text, at)
        if m is None:
            raise NotMapped(
                f"script {text!r}: {text[at]!r} (at character {at + 1}) has no Crux equivalent",
                "Crux's condition language has no ternary, bit operators or '..' (docs/trees.md)",
            )
        piece = m.group()
        if m.lastgroup == "name" and piece not in ("true", "false"):
            piece = "{" + piece.lstrip("@") + "}"
        out.append(piece)
        at = m.end()
    return "".join(out)


def check_script(text: str, parse: Callable[[str], object]) -> None:
    """NotMapped with the parser's message when `parse` refuses `text` (Crux's syntax)."""
    try:
        parse(text)
    except ExpressionError as err:
        raise NotMapped(f"{text!r}: {err.message} (at character {err.offset + 1})") from None


# -- Crux -> BT.CPP ------------------------------------------------------------------------


def _count(value: str | int) -> int:
    """A Crux threshold or repeat count as BT.CPP's number (`all`, `forever`: -1)."""
    return -1 if value in ("all", "forever") else 1 if value == "one" else int(value)


def msec(seconds: float) -> int | None:
    """`seconds` as whole milliseconds, None when that is not exact."""
    ms = round(seconds * 1000)
    return ms if ms / 1000 == seconds else None


def to_btcpp(typ: str, p: dict[str, Any]) -> tuple[str, dict[str, str]] | None:
    """The BT.CPP built-in and attributes for Crux node `typ` with params `p` (JSON-mode,
    defaults left out); None when no built-in says exactly that."""
    if typ in SAME:
        return SAME[typ], {}
    if typ == "parallel" and p.get("decide", "each_child") == "each_child":
        s, f = _count(p.get("success", "all")), _count(p.get("failure", "one"))
        return "Parallel", {"success_count": str(s), "failure_count": str(f)}
    if typ == "parallel_all":
        return "ParallelAll", {"max_failures": str(_count(p.get("failure", 1)))}
    if typ == "retry":
        return "RetryUntilSuccessful", {"num_attempts": str(_count(p["attempts"]))}
    if typ == "repeat":
        return "Repeat", {"num_cycles": str(_count(p["times"]))}
    if typ in ("timeout", "delay", "wait"):
        ms = msec(p.get("seconds", 0.0))
        bt, port = {"timeout": ("Timeout", "msec"), "delay": ("Delay", "delay_msec")}.get(
            typ, ("Sleep", "msec")
        )
        return (bt, {port: str(ms)}) if ms is not None else None
    if typ == "run_once" and p.get("then", "success") != "failure":
        return "RunOnce", {"then_skip": "false" if p.get("then") == "same" else "true"}
    if typ == "try_catch":
        return "TryCatch", {"catch_on_halt": encode(p.get("catch_on_halt", False))}
    if typ == "precondition":
        code = script_to_btcpp(p["when"])
        other = p.get("otherwise", "failure").upper()
        return None if code is None else ("Precondition", {"if": code, "else": other})
    if typ in ("script", "script_condition"):
        code = script_to_btcpp(p["code"])
        bt = "Script" if typ == "script" else "ScriptCondition"
        return None if code is None else (bt, {"code": code})
    if typ == "switch":
        cases = p["cases"]
        if not 2 <= len(cases) <= MAX_SWITCH or any(encode(c).startswith(JSON) for c in cases):
            return None
        attrs = {"variable": braced(p["variable"])}
        attrs |= {f"case_{i}": encode(c) for i, c in enumerate(cases, 1)}
        return f"Switch{len(cases)}", attrs
    return None


# -- BT.CPP -> Crux ------------------------------------------------------------------------

Attrs = dict[str, str]


def _int(attrs: Attrs, port: str, default: int | None = None) -> int:
    text = attrs.get(port)
    if text is None:
        if default is None:
            raise NotMapped(f"'{port}' is required")
        return default
    if unbraced(text) is not None:
        raise NotMapped(
            f"'{port}' reads the blackboard entry {text}: Crux takes a number here",
            "write the number (a tree param, ${params.NAME}, in the YAML)",
        )
    try:
        return int(text.strip())
    except ValueError:
        raise NotMapped(f"'{port}' must be a whole number, got {text!r}") from None


def _threshold(n: int) -> str | int:
    return "all" if n == -1 else "one" if n == 1 else n


def _times(n: int) -> str | int:
    return "forever" if n == -1 else n


def _status(text: str, port: str) -> str:
    value = text.strip().upper()
    if value not in ("SUCCESS", "FAILURE"):
        raise NotMapped(
            f"'{port}' is {text!r}: Crux returns SUCCESS or FAILURE here",
            "py_trees has no SKIPPED, and RUNNING would never finish",
        )
    return value.lower()


def _flag(text: str, port: str) -> bool:
    value = text.strip().lower()
    if value not in ("true", "false"):
        raise NotMapped(f"'{port}' must be true or false, got {text!r}")
    return value == "true"


def _parallel(a: Attrs) -> tuple[str, dict[str, Any]]:
    s, f = _int(a, "success_count", -1), _int(a, "failure_count", 1)
    return "parallel", {"success": _threshold(s), "failure": _threshold(f)}


def _sleep(port: str, typ: str) -> Callable[[Attrs], tuple[str, dict[str, Any]]]:
    def read(a: Attrs) -> tuple[str, dict[str, Any]]:
        return typ, {"seconds": _int(a, port) / 1000}

    return read


def _run_once(a: Attrs) -> tuple[str, dict[str, Any]]:
    skip = _flag(a.get("then_skip", "true"), "then_skip")
    return "run_once", {"then": "success" if skip else "same"}


def _precondition(a: Attrs) -> tuple[str, dict[str, Any]]:
    if "if" not in a:
        raise NotMapped("'if' is required")
    other = _status(a.get("else", "FAILURE"), "else")
    return "precondition", {"when": script_from_btcpp(a["if"]), "otherwise": other}


def _script(typ: str) -> Callable[[Attrs], tuple[str, dict[str, Any]]]:
    def read(a: Attrs) -> tuple[str, dict[str, Any]]:
        if "code" not in a:
            raise NotMapped("'code' is required")
        return typ, {"code": script_from_btcpp(a["code"])}

    return read


def _switch(a: Attrs) -> tuple[str, dict[str, Any]]:
    key = unbraced(a.get("variable", ""))
    if key is None:
        raise NotMapped(
            f"'variable' must name a blackboard entry in braces, got {a.get('variable')!r}"
        )
    cases = sorted(k for k in a if k.startswith("case_"))
    return "switch", {"variable": key, "cases": [decode(a[k]) for k in cases]}


def _set(a: Attrs) -> tuple[str, dict[str, Any]]:
    """SetBlackboard: a `set`, or a `script` copying the entry a `{key}` value names."""
    if "value" not in a or "output_key" not in a:
        raise NotMapped("'value' and 'output_key' are required")
    key = unbraced(a["output_key"]) or a["output_key"]
    source = unbraced(a["value"])
    if source is not None:
        return "script", {"code": f"{{{key}}} := {{{source}}}"}
    return "set", {"key": key, "value": decode(a["value"])}


FROM: dict[str, Callable[[Attrs], tuple[str, dict[str, Any]]]] = {
    **{bt: (lambda _a, t=typ: (t, {})) for typ, bt in SAME.items()},
    "AlwaysFailure": lambda _a: ("fail", {}),
    "Parallel": _parallel,
    "ParallelAll": lambda a: ("parallel_all", {"failure": _threshold(_int(a, "max_failures", 1))}),
    "RetryUntilSuccessful": lambda a: ("retry", {"attempts": _times(_int(a, "num_attempts"))}),
    "Repeat": lambda a: ("repeat", {"times": _times(_int(a, "num_cycles"))}),
    "Timeout": _sleep("msec", "timeout"),
    "Delay": _sleep("delay_msec", "delay"),
    "Sleep": _sleep("msec", "wait"),
    "RunOnce": _run_once,
    "TryCatch": lambda a: (
        "try_catch",
        {"catch_on_halt": _flag(a.get("catch_on_halt", "false"), "catch_on_halt")},
    ),
    "Precondition": _precondition,
    "Script": _script("script"),
    "ScriptCondition": _script("script_condition"),
    **{f"Switch{n}": _switch for n in range(2, MAX_SWITCH + 1)},
    "SetBlackboard": _set,
}
# the ports each built-in takes (BT.CPP refuses others: "Possible typo?")
PORTS: dict[str, tuple[str, ...]] = {
    "Parallel": ("success_count", "failure_count"),
    "ParallelAll": ("max_failures",),
    "RetryUntilSuccessful": ("num_attempts",),
    "Repeat": ("num_cycles",),
    "Timeout": ("msec",),
    "Delay": ("delay_msec",),
    "Sleep": ("msec",),
    "RunOnce": ("then_skip",),
    "TryCatch": ("catch_on_halt",),
    "Precondition": ("if", "else"),
    "Script": ("code",),
    "ScriptCondition": ("code",),
    **{
        f"Switch{n}": ("variable", *(f"case_{i}" for i in range(1, n + 1)))
        for n in range(2, MAX_SWITCH + 1)
    },
    "SetBlackboard": ("value", "output_key"),
}
