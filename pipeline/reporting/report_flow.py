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
def report_flow(reports_dir: str, device: str) -> ReportResult:
    """Write ``reports_dir``/README.md, index.html and plots/ (replaced whole)."""
    logger = get_run_logger()
    reports = Path(reports_dir)
    files = read_inputs(reports)
    plots_dir = reports / "plots"
    staging = reports / ".plots.tmp"
    shutil.rmtree(staging, ignore_errors=True)
    rendered = render_dvc_plots(staging)
    shutil.rmtree(plots_dir, ignore_errors=True)
    staging.rename(plots_dir)
    plots = [plots_dir / p.image.name for p in rendered]
    inputs = ReportInputs(reports, files, plots, locked_stages(), flow_timings(), changed_params(),
                          git_revision(), hardware(device), example_images(reports))
    text = render_markdown(inputs)
    page = render_html(text, reports)
    atomic_write_text(reports / "README.md", text)
    atomic_write_text(reports / "index.html", page)
    logger.info("report: %d plots, %d stages, %d params off the defaults, %.1f MB page", len(plots),
                len(inputs.locked), len(inputs.params_changed), len(page) / 1e6)
    return ReportResult(reports / "README.md", reports / "index.html", plots)
