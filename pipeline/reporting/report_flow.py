"""Prefect flow of the ``report`` stage: every stage's results in reports/README.md and the
self-contained reports/index.html, the `dvc plots` rendered into reports/plots/."""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

from pipeline.io import atomic_write_text
from pipeline.orchestration import get_run_logger, stage_flow
from pipeline.reporting.dvc_plots import render_dvc_plots
from pipeline.reporting.html_page import render_html
from pipeline.reporting.provenance import git_revision, hardware
from pipeline.reporting.run_record import changed_params, flow_timings, locked_stages
from pipeline.reporting.run_report import ReportInputs, example_images, read_inputs, render_markdown


@dataclass(frozen=True)
class ReportResult:
    markdown: Path
    html: Path
    plots: list[Path]


@stage_flow("report")
def report_flow(markdown: str, html: str, plots: str, device: str, sources: dict[str, str] | None = None,
                image_dirs: dict[str, str] | None = None) -> ReportResult:
    """Write the Markdown report ``markdown``, the page ``html`` and the rendered plots in the
    directory ``plots`` (replaced whole). ``sources``: run_report.INPUTS name -> file, ``image_dirs``:
    the scenes, detector and grasp example directories (both by default under the Markdown's
    directory, which its image links are relative to)."""
    logger = get_run_logger()
    reports = Path(markdown).parent
    files = read_inputs(reports, sources)
    plots_dir = Path(plots)
    staging = plots_dir.with_name(f".{plots_dir.name}.tmp")
    shutil.rmtree(staging, ignore_errors=True)
    rendered = render_dvc_plots(staging)
    shutil.rmtree(plots_dir, ignore_errors=True)
    staging.rename(plots_dir)
    images = [plots_dir / p.image.name for p in rendered]
    inputs = ReportInputs(reports, files, images, locked_stages(), flow_timings(), changed_params(),
                          git_revision(), hardware(device), example_images(reports, image_dirs))
    text = render_markdown(inputs)
    page = render_html(text, reports)
    atomic_write_text(markdown, text)
    atomic_write_text(html, page)
    logger.info("report: %d plots, %d stages, %d params off the defaults, %.1f MB page", len(images),
                len(inputs.locked), len(inputs.params_changed), len(page) / 1e6)
    return ReportResult(Path(markdown), Path(html), images)
