"""`dvc plots show` and `dvc plots diff` rendered to PNG files offline.

DVC's own HTML loads Vega from a CDN; here ``dvc plots show --json`` (or ``dvc plots diff
REV... --json``: every revision's curve overlaid, one colour a revision) gives every plot of
``dvc.yaml`` as a Vega-Lite spec with its data inlined (or, for image plots, the image of
each revision), and vl-convert renders the specs without a browser or the network.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from pipeline.errors import ConfigError
from pipeline.io import atomic_write_bytes


@dataclass(frozen=True)
class RenderedPlot:
    source: str      # the plot's file in dvc.yaml, e.g. reports/align_curve.csv
    image: Path      # the PNG written


def _file_name(source: str, index: int) -> str:
    stem = re.sub(r"[^A-Za-z0-9]+", "_", Path(source).with_suffix("").as_posix().removeprefix("reports/")).strip("_")
    return f"{stem}.png" if index == 0 else f"{stem}_{index}.png"


def render_dvc_plots(out_dir: str | Path, scale: float = 1.5, revisions: list[str] | None = None
                     ) -> list[RenderedPlot]:
    """Render every plot of the workspace into ``out_dir`` (``<source stem>.png``); with
    ``revisions`` (git revisions or experiment names, ``workspace`` for the working tree),
    the plots of those revisions overlaid (``dvc plots diff``; an image plot gives one file
    a revision)."""
    import vl_convert

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rendered = []
    command = ["plots", "diff", *revisions] if revisions else ["plots", "show"]
    with tempfile.TemporaryDirectory() as scratch:   # where DVC copies image plots
        proc = subprocess.run([sys.executable, "-m", "dvc", *command, "--json", "-o", scratch],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise ConfigError(f"`dvc {' '.join(command)}` failed: {proc.stderr.strip() or proc.stdout.strip()}")
        shown = json.loads(proc.stdout)
        for error in [] if revisions else shown.get("errors", []):   # a plot file missing or unreadable
            # (a diff draws what the revisions have: a plot new in one of them is drawn from that one)
            raise ConfigError(f"{error.get('source', '?')}: cannot plot it ({error.get('msg', error)}); "
                              "run `dvc repro` for the stage that writes it")
        for source, items in sorted(shown.get("data", {}).items()):
            for i, item in enumerate(items):
                target = out / _file_name(source, i)
                if item["type"] == "vega":
                    spec = item["content"]
                    atomic_write_bytes(target, vl_convert.vegalite_to_png(spec, scale=scale))
                elif item["type"] == "image":
                    shutil.copyfile(item["url"], target)
                else:
                    continue
                rendered.append(RenderedPlot(source, target))
    return rendered
