"""Reading XML that a user hands in, with every element's line and column.

expat directly (the stdlib's ElementTree drops positions): a document type declaration is
refused outright, so no entity is ever declared, expanded or fetched (no external entities,
no "billion laughs"); the text is bounded in size, nesting depth and element count.
BehaviorTree.CPP's files never need a DTD.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from xml.parsers import expat

MAX_BYTES = 4 * 1024 * 1024
MAX_DEPTH = 200
MAX_ELEMENTS = 100_000
_BARE = re.compile(rb"&(?!(?:amp|lt|gt|quot|apos|#[0-9]+|#x[0-9a-fA-F]+);)|<")


class XmlError(ValueError):
    """The text is not XML this reader accepts; `line` and `col` are 1-based."""

    def __init__(self, message: str, line: int, col: int) -> None:
        super().__init__(message)
        self.message, self.line, self.col = message, line, col


@dataclass
class Element:
    """One element: its tag, attributes in document order, children and where it starts."""

    tag: str
    attrs: dict[str, str]
    line: int
    col: int
    children: list[Element] = field(default_factory=list)
    text: str = ""


def parse(data: bytes) -> Element:
    """The root element of `data`; XmlError at the first problem."""
    if len(data) > MAX_BYTES:
        raise XmlError(f"the file has {len(data)} bytes, more than the {MAX_BYTES} allowed", 1, 1)
    parser = expat.ParserCreate()
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[Element] = []
    roots: list[Element] = []
    count = 0

    def where() -> tuple[int, int]:
        return parser.CurrentLineNumber, parser.CurrentColumnNumber + 1

    def start(tag: str, attrs: dict[str, str]) -> None:
        nonlocal count
        count += 1
        if count > MAX_ELEMENTS:
            raise XmlError(f"more than {MAX_ELEMENTS} elements", *where())
        if len(stack) >= MAX_DEPTH:
            raise XmlError(f"elements nested deeper than {MAX_DEPTH}", *where())
        element = Element(tag, dict(attrs), *where())
        (stack[-1].children if stack else roots).append(element)
        stack.append(element)

    def end(_tag: str) -> None:
        stack.pop()

    def text(data: str) -> None:
        if stack:
            stack[-1].text += data

    def doctype(*_args: object) -> None:
        raise XmlError("a document type declaration (<!DOCTYPE>) is not accepted", *where())

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = text
    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = doctype
    parser.ExternalEntityRefHandler = lambda *_a: 0  # never fetched (refused above anyway)
    try:
        parser.Parse(data, True)
    except expat.ExpatError as err:
        message = expat.errors.messages[err.code]
        lines = data.splitlines()
        line = lines[err.lineno - 1] if err.lineno <= len(lines) else b""
        if line[err.offset : err.offset + 1] in (b"&", b"<") or _bare_in_attribute(
            line, err.offset
        ):
            message += (
                ": a bare & or < inside an attribute is not XML (BT.CPP's parser lets it"
                " pass): write &amp; and &lt;"
            )
        raise XmlError(message, err.lineno, err.offset + 1) from None
    if not roots:
        raise XmlError("no root element", 1, 1)
    return roots[0]


def _bare_in_attribute(line: bytes, offset: int) -> bool:
    """Whether the error at `offset` lies in an attribute value holding a bare & or <.

    expat reports `x&y` at the closing quote, not at the `&`, so the value is searched.
    """
    opening = max(line.rfind(b'="', 0, offset), line.rfind(b"='", 0, offset))
    if opening < 0:
        return False
    quote, value = line[opening + 1 : opening + 2], line[opening + 2 : offset]
    return quote not in value and _BARE.search(line, opening + 2, offset + 1) is not None
