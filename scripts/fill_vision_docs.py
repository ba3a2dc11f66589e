"""Put the files scripts/vision_docs.sh made into docs/vision.md, between its markers.

``<!-- begin NAME -->`` ... ``<!-- end NAME -->`` takes docs/vision/NAME verbatim, as a
code block; ``evaluation`` takes the detection lines, the AUCs and the rules of
docs/vision/evaluation/report.md. Nothing else of the page changes.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "vision.md"
FILES = ROOT / "docs" / "vision"
BLOCK = re.compile(r"(<!-- begin (\S+) -->\n).*?(<!-- end \2 -->)", re.DOTALL)
SECTIONS = ("## Detection", "## AUC", "## Threshold rules")
"""The report's sections the page shows: the detection figures, the AUCs and the rules."""


def _report() -> str:
    lines = (FILES / "evaluation" / "report.md").read_text().splitlines()
    kept, keep = [lines[2], ""], False
    for line in lines:
        if line.startswith("## "):
            keep = line.startswith(SECTIONS)
        if keep and not line.startswith("!["):
            kept.append(line.replace("## ", "### ", 1) if line.startswith("## ") else line)
    return "\n".join(kept).rstrip() + "\n"


def _content(name: str) -> str:
    if name == "evaluation":
        return _report()
    return "```\n" + (FILES / name).read_text().rstrip() + "\n```\n"


def main() -> int:
    page = PAGE.read_text()
    filled = BLOCK.sub(lambda m: m.group(1) + _content(m.group(2)) + m.group(3), page)
    PAGE.write_text(filled)
    return 0


if __name__ == "__main__":
    sys.exit(main())
