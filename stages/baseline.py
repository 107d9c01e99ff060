"""DVC stage `baseline@METHOD`: one text-knowledge baseline (text_triple, text_triple_lora,
document, document_lora) trained on the comparison budget and scored on the comparison
sample -> reports/comparison/baselines/METHOD.json and its predictions in
reports/comparison/baselines/METHOD/."""

import sys

from pipeline.baselines.flows import baseline_flow, write_baseline
from pipeline.baselines.model import METHODS
from pipeline.errors import ConfigError
from pipeline.orchestration import run_stage
from pipeline.params import load_params


def main() -> None:
    params = load_params()
    if len(sys.argv) != 2 or sys.argv[1] not in METHODS:
        raise ConfigError(f"usage: python stages/baseline.py METHOD (one of {', '.join(METHODS)})")
    method = sys.argv[1]
    c, paths = params.comparison, params.paths
    result = baseline_flow(method, paths.comparison_train, paths.qa_files(), paths.graph_dirs,
                           params.ingest.documents_dir, params.align, c, params.scoring, params.seed)
    write_baseline(result, c.epochs, f"{paths.baselines}/{method}", f"{paths.baselines}/{method}.json",
                   {"method": method, "backbone": params.align.backbone.model_path,
                    "retrieval_tokens": c.retrieval_tokens})


if __name__ == "__main__":
    run_stage(main)
