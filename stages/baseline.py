"""DVC stage `baseline@METHOD`: one text-knowledge baseline (text_triple, text_triple_lora,
document, document_lora) trained on the comparison budget and scored on the comparison
sample -> reports/comparison/baselines/METHOD.json and its predictions in
reports/comparison/baselines/METHOD/."""

import sys

from pipeline.baselines.flows import baseline_flow
from pipeline.baselines.model import METHODS
from pipeline.errors import ConfigError
from pipeline.io import atomic_directory, atomic_write_json, dumps_json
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
    with atomic_directory(f"{paths.baselines}/{method}") as tmp:
        for name, predictions in result.predictions.items():
            (tmp / f"{name}.json").write_text(dumps_json(predictions), encoding="utf-8")
    last = result.curve[-1] if result.curve else None
    atomic_write_json(f"{paths.baselines}/{method}.json", {
        "method": method, "source": result.config.source, "lora": result.config.lora,
        "decoder": result.config.decoder, "backbone": params.align.backbone.model_path,
        "context_window": result.window, "retrieval_tokens": c.retrieval_tokens,
        "train_pairs": result.train_pairs, "trained_on": result.trained_on, "epochs": c.epochs if last else 0,
        "trainable_parameters": result.trainable_parameters,
        "final_loss": round(last.loss, 5) if last else None, "seconds": round(result.seconds, 1),
        **result.metrics, "not_scored": result.skipped,
    })


if __name__ == "__main__":
    run_stage(main)
