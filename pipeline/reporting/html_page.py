"""The run report as one self-contained HTML page: Markdown (python-markdown, tables) with
every image inlined as a ``data:`` URI and the style sheet in the page, so it opens offline
from anywhere (no CDN, no file next to it)."""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

import markdown

from pipeline.errors import ConfigError

STYLE = """
body { font: 15px/1.5 system-ui, sans-serif; max-width: 1100px; margin: 2em auto; padding: 0 1em; color: #222; }
h1 { border-bottom: 2px solid #444; } h2 { border-bottom: 1px solid #ccc; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 3px 7px; text-align: left; vertical-align: top; }
th { background: #f0f0f0; } tr:nth-child(even) td { background: #fafafa; }
img { max-width: 100%; border: 1px solid #ddd; }
code { background: #f4f4f4; padding: 0 3px; }
"""
MIME = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".svg": "image/svg+xml"}


def _inline_images(body: str, base: Path) -> str:
    def data_uri(match: re.Match) -> str:
        src = html.unescape(match.group(2))
        path = base / src
        if "://" in src or not path.is_file():
            raise ConfigError(f"report: image {src!r} is not a file under {base}/")
        mime = MIME.get(path.suffix.lower())
        if mime is None:
            raise ConfigError(f"report: image {src!r} has no known type (png, jpg, svg)")
        encoded = base64.b64encode(path.read_bytes()).decode()
        return f'{match.group(1)}"data:{mime};base64,{encoded}"'
    return re.sub(r'(<img[^>]*?\bsrc=)"([^"]+)"', data_uri, body)


def render_html(markdown_text: str, base: Path, title: str = "AssemMate run report") -> str:
    """``markdown_text`` as a standalone page; image paths are relative to ``base``."""
    body = markdown.markdown(markdown_text, extensions=["tables"], output_format="html")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>{STYLE}</style></head>\n<body>\n"
            f"{_inline_images(body, base)}\n</body></html>\n")
