"""Load-time problems: `file:line:col: message`, the node's path and a hint, all collected.

Validation never stops at the first problem: every check appends to a `Problems` list and
the caller raises `TreeInvalid` once at the end, so an engineer fixes a file in one pass.

Output stays readable and bounded whatever a file holds: a message quotes a user's value
through `echo` (escaped to ASCII, so invisible and look-alike characters show, and cut to
`MAX_ECHO` characters); every problem is cleaned when recorded (characters that do not print
are escaped, each part is cut to `MAX_TEXT`), and `shown` lists at most `MAX_SHOWN` problems
of one file.
"""

from __future__ import annotations

import difflib
from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import yaml

MAX_ECHO = 60  # characters of a user's value quoted in a message
MAX_TEXT = 400  # characters of a message, a node path or a hint as recorded
MAX_SHOWN = 50  # problems listed per file; the rest are counted


@dataclass(frozen=True)
class Problem:
    """One error, located in a source file (line and column are 1-based)."""

    file: str
    line: int
    col: int
    message: str
    path: str = ""  # node path in the tree, e.g. main/retry/grasp
    hint: str = ""

    def __str__(self) -> str:
        text = f"{self.file}:{self.line}:{self.col}: {self.message}"
        if self.path:
            text += f" [at {self.path}]"
        if self.hint:
            text += f" ({self.hint})"
        return text


class TreeInvalid(Exception):
    """A tree (or its task spec) failed validation; `problems` holds every error found."""

    def __init__(self, problems: list[Problem]):
        super().__init__("\n".join(str(p) for p in problems))
        self.problems = problems


class Problems(list[Problem]):
    """Collector of problems with helpers to locate them from YAML marks."""

    def at(
        self,
        file: str,
        mark: yaml.Mark | None,
        message: str,
        path: str = "",
        hint: str = "",
    ) -> None:
        line, col = (mark.line + 1, mark.column + 1) if mark is not None else (1, 1)
        segments = (s if len(s) <= MAX_ECHO else s[: MAX_ECHO - 3] + "..." for s in path.split("/"))
        path = _printable("/".join(segments), ascii_only=True)  # node names are ASCII
        file, message, hint = (_printable(t) for t in (file, message, hint))
        self.append(Problem(file, line, col, message, path, hint))

    def raise_if_any(self) -> None:
        if self:
            raise TreeInvalid(sorted(self, key=lambda p: (p.file, p.line, p.col)))


def shown(problems: Iterable[Problem]) -> list[str]:
    """The lines to print: every problem, at most `MAX_SHOWN` per file, then a count."""
    lines: list[str] = []
    per_file: Counter[str] = Counter()
    for problem in problems:
        per_file[problem.file] += 1
        if per_file[problem.file] <= MAX_SHOWN:
            lines.append(str(problem))
    for file, count in per_file.items():
        if count > MAX_SHOWN:
            lines.append(f"{file}: {count - MAX_SHOWN} more problem(s) not shown")
    lines.append(f"{sum(per_file.values())} problem(s)")
    return lines


def echo(value: object) -> str:
    """A user's value as a message quotes it: a Python literal with every non-ASCII and
    control character escaped (`'release\\u200b'`), cut to `MAX_ECHO` characters."""
    text = value if isinstance(value, str) else ascii(value)
    quoted = ascii(text[:MAX_ECHO]) if isinstance(value, str) else text[:MAX_ECHO]
    return quoted if len(text) <= MAX_ECHO else f"{quoted}... ({len(text)} characters)"


def validation_message(error: Mapping[str, Any]) -> str:
    """The one wording of a pydantic validation error (`ValidationError.errors()` entry) in a
    YAML file: an unknown key, a missing one, or a bad value with what was given when that is
    a scalar. Where it points (the key or its value) is the caller's: files differ there."""
    where = ".".join(str(p) for p in error["loc"])
    if error["type"] == "extra_forbidden":
        return f"unknown key {echo(where)}"
    if error["type"] == "missing":
        return f"'{where}' is required"
    message = f"'{where}': {error['msg']}" if where else str(error["msg"])
    if not isinstance(error["input"], dict | list):
        message += f", got {echo(error['input'])}"
    return message


def _printable(text: str, ascii_only: bool = False) -> str:
    """`text` cut to `MAX_TEXT` characters, with characters that do not print (and with
    `ascii_only`, non-ASCII ones) escaped."""
    if len(text) > MAX_TEXT:
        text = text[: MAX_TEXT - 3] + "..."
    if text.isprintable() and (text.isascii() or not ascii_only):
        return text
    keep = (lambda c: c.isprintable() and c.isascii()) if ascii_only else str.isprintable
    return "".join(c if keep(c) else ascii(c)[1:-1] for c in text)


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """`did you mean 'x'?` for the closest choice, or a list of choices when none is close."""
    options = sorted(set(choices))
    close = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    if close:
        return f"did you mean {echo(close[0])}?"
    if len(options) <= 12:
        return "expected one of: " + ", ".join(echo(o) for o in options) if options else ""
    return ""
