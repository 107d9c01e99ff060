"""Reading QA files in the published AssemMate format: a JSON list of
``{"input": question, "output": answer}`` objects (``output`` optional for questions to
answer). Errors name the file and the item: ``qa.json: item 3: 'input' must be a non-empty string``.
"""

from __future__ import annotations

import json
from pathlib import Path

from pipeline.errors import AssemMateError


class QAFileError(AssemMateError):
    """A QA file that is not a list of {"input", "output"?} objects."""


def read_questions(path: str | Path) -> list[dict]:
    """The file's items as ``{"input": str, "output": str | None}`` (other keys kept)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise QAFileError(f"{path}: no such QA file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise QAFileError(f"{path}: not a valid UTF-8 JSON file ({e})") from None
    if not isinstance(data, list):
        raise QAFileError(f"{path}: expected a JSON list of {{\"input\", \"output\"}} objects, "
                          f"got {type(data).__name__}")
    items = []
    for i, item in enumerate(data):
        if not isinstance(item, dict):
            raise QAFileError(f"{path}: item {i}: expected an object with 'input', got {item!r:.60}")
        question, answer = item.get("input"), item.get("output")
        if not isinstance(question, str) or not question.strip():
            raise QAFileError(f"{path}: item {i}: 'input' must be a non-empty string")
        if answer is not None and not isinstance(answer, str):
            raise QAFileError(f"{path}: item {i}: 'output' must be a string when given")
        items.append({**item, "input": question.strip(), "output": answer})
    return items
