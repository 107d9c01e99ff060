"""DVC stage `report`: every stage's report files -> reports/README.md, the self-contained
reports/index.html (opens offline) and reports/plots/ (`dvc plots show`, rendered offline)."""

from pipeline.orchestration import run_stage
from pipeline.params import load_params
from pipeline.reporting.report_flow import report_flow


def main() -> None:
    params = load_params()
    paths = params.paths
    sources = {"qa_metrics": paths.qa_metrics, "predictions": paths.prediction_file("test"),
               "handwritten_predictions": paths.prediction_file("handwritten"),
               "align": paths.align_report, "comparison_md": paths.comparison_markdown,
               "scenes": paths.scenes_report, "detector": paths.detector_report, "grasp": paths.grasp_metrics}
    image_dirs = {"scenes": paths.scene_examples, "detector": paths.detector_examples, "grasp": paths.grasp_episodes}
    report_flow(paths.report_markdown, paths.report_html, paths.report_plots, params.align.device, sources, image_dirs)


if __name__ == "__main__":
    run_stage(main)
