"""DVC stage `graph_encoder`: CompGCN by link prediction -> models/graph_encoder/,
data/embeddings/structural/<graph_id>.safetensors, link-prediction metrics and loss curve."""

import json
from pathlib import Path

from pipeline.encoders.checkpoint import save_graph_encoder
from pipeline.encoders.flows import graph_encoder_flow
from pipeline.encoders.store import save_vectors
from pipeline.encoders.vocabulary import Dictionary
from pipeline.io import atomic_directory, atomic_write_json, atomic_write_text
from pipeline.orchestration import run_stage
from pipeline.params import load_params


def main() -> None:
    params = load_params()
    p, paths = params.graph_encoder, params.paths
    splits = json.loads(Path(paths.splits).read_text(encoding="utf-8"))
    dictionary = Dictionary.load(f"{paths.semantic}/dictionary.json")
    result = graph_encoder_flow(paths.graph_dirs, splits["test"], dictionary.names, p, params.seed,
                                f"{paths.semantic}/vectors.safetensors")
    save_graph_encoder(result.main.model, paths.graph_encoder, variant=result.main.variant,
                       text_encoder=params.text_encoder.model_path, text_encoder_fingerprint=result.text_fingerprint)
    with atomic_directory(paths.structural) as tmp:
        for graph_id, (names, vectors) in result.embeddings.items():
            save_vectors(tmp / f"{graph_id}.safetensors", names, vectors, graph_id=graph_id)
    rows = ["epoch," + ",".join(v.variant for v in result.variants)]
    for epoch in range(len(result.main.curve)):
        rows.append(f"{epoch + 1}," + ",".join(f"{v.curve[epoch]:.6f}" for v in result.variants))
    atomic_write_text(paths.graph_encoder_loss, "\n".join(rows) + "\n")
    atomic_write_json(paths.graph_encoder_report, {
        "main": result.main.variant,
        "held_out_edges": result.held_out_edges,
        "link_prediction": {v.variant: {**{k: round(x, 4) for k, x in v.metrics.items() if k != "by_relation"},
                                        "train_seconds": round(v.seconds, 1)} for v in result.variants},
        "mrr_by_relation": {v.variant: v.metrics["by_relation"] for v in result.variants},
    })


if __name__ == "__main__":
    run_stage(main)
