"""The web adapter talks to the core through its types: no explicit ``Any``, no ``getattr``."""

from __future__ import annotations

import re
from pathlib import Path

import virtual_borders.web

WEB = Path(virtual_borders.web.__file__).resolve().parent


def test_no_explicit_any_and_no_getattr_in_web() -> None:
    sources = sorted(WEB.glob("*.py"))
    assert len(sources) >= 6
    for source in sources:
        text = source.read_text(encoding="utf-8")
        assert not re.search(r"\bgetattr\(", text), source.name
        assert not re.search(r"\bimport Any\b|\bAny\b[\],]|\[Any\b", text), source.name
