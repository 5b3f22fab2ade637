"""The fenced code blocks of a docs page, for the tests that run what a page shows."""

from __future__ import annotations

import re
from pathlib import Path

FENCE = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```", re.M | re.S)


def fenced_blocks(page: Path) -> list[tuple[str, dict[str, str], str]]:
    """(language, the info string's `key=value` attributes, body) of each fenced block."""
    found = []
    for lang, info, body in FENCE.findall(page.read_text()):
        attrs = dict(token.split("=", 1) for token in info.split())
        found.append((lang, attrs, body))
    return found
