"""SpecError: one message naming the file, the table and key, the line and the value."""

from __future__ import annotations

import re


class SpecError(Exception):
    """A spec that breaks the contract. str() is the one line the CLI prints (exit code 2)."""

    def __init__(self, file: str, key: str, message: str, value=None, line: int | None = None):
        self.file = file
        self.key = key
        self.message = message
        self.value = value
        self.line = line
        super().__init__(self.render())

    def render(self) -> str:
        where = f"{self.file}:{self.line}" if self.line else self.file
        shown = "" if self.value is None else f"={_show(self.value)}"
        key = f" {self.key}{shown}:" if self.key else ""
        return f"{where}:{key} {self.message}"


def _show(value) -> str:
    text = repr(value) if isinstance(value, str) else str(value)
    return text if len(text) <= 80 else text[:77] + "..."


def locate(text: str, table: str, key: str | None) -> int | None:
    """Best-effort line number of `key` inside `[table]` (or of the table header)."""
    lines = text.splitlines()
    header = re.compile(r"^\s*\[\s*" + re.escape(table) + r"\s*\]\s*(#.*)?$")
    any_header = re.compile(r"^\s*\[")
    start = None
    for i, line in enumerate(lines):
        if header.match(line):
            start = i
            break
    if start is None:
        if table and "." in table:
            parent, _, child = table.rpartition(".")
            return locate(text, parent, child)
        # a top-level `table = value` line before the first header
        top = re.compile(r"^\s*(" + re.escape(table) + r'|"' + re.escape(table) + r'")\s*=')
        for i, line in enumerate(lines):
            if any_header.match(line):
                break
            if top.match(line):
                return i + 1
        return None
    if key is None:
        return start + 1
    keypat = re.compile(r"^\s*(" + re.escape(key) + r'|"' + re.escape(key) + r'")\s*=')
    for j in range(start + 1, len(lines)):
        if any_header.match(lines[j]):
            break
        if keypat.match(lines[j]):
            return j + 1
    return start + 1
