"""Load-time problems: `file:line:col: message`, the node's path and a hint, all collected.

Validation never stops at the first problem: every check appends to a `Problems` list and
the caller raises `TreeInvalid` once at the end, so an engineer fixes a file in one pass.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass

import yaml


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
        self.append(Problem(file, line, col, message, path, hint))

    def raise_if_any(self) -> None:
        if self:
            raise TreeInvalid(sorted(self, key=lambda p: (p.file, p.line, p.col)))


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """`did you mean 'x'?` for the closest choice, or a list of choices when none is close."""
    options = sorted(set(choices))
    close = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    if close:
        return f"did you mean '{close[0]}'?"
    if len(options) <= 12:
        return "expected one of: " + ", ".join(options) if options else ""
    return ""
