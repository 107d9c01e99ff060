"""DVC stage `report`: every stage's report files -> reports/README.md, the self-contained
reports/index.html (opens offline) and reports/plots/ (`dvc plots show`, rendered offline)."""

from pipeline.orchestration import run_stage
from pipeline.params import load_params
from pipeline.reporting.report_flow import report_flow


def main() -> None:
    params = load_params()
    report_flow("reports", params.align.device)


if __name__ == "__main__":
    run_stage(main)
