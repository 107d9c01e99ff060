"""DVC stage `ablate@NAME`: one variant of our model (comparison.ablations.NAME: align
overrides) trained on the comparison budget and scored on the comparison sample ->
reports/comparison/ablations/NAME.json and its predictions in reports/comparison/ablations/NAME/."""

import sys

from pipeline.alignment.flows import ablation_flow, ablation_params
from pipeline.errors import ConfigError
from pipeline.io import atomic_directory, atomic_write_json, dumps_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params


def main() -> None:
    params = load_params()
    c, paths = params.comparison, params.paths
    if len(sys.argv) != 2 or sys.argv[1] not in c.ablations:
        raise ConfigError(f"usage: python stages/ablate.py NAME (one of {', '.join(c.ablations)} in "
                          "comparison.ablations)")
    name = sys.argv[1]
    # paths.comparison_train already holds the comparison's training pairs: use them all
    p = ablation_params(params.align, c.ablations[name], None, c.epochs, name)
    result = ablation_flow(name, paths.comparison_train, paths.qa_files(),
                           {"test": c.test_questions, "random": c.random_questions},
                           paths.graph_dirs, paths.semantic, paths.graph_encoder, p, params.scoring, params.seed)
    with atomic_directory(f"{paths.ablations}/{name}") as tmp:
        for set_name, predictions in result.predictions.items():
            (tmp / f"{set_name}.json").write_text(dumps_json(predictions), encoding="utf-8")
    fit = result.fit
    atomic_write_json(f"{paths.ablations}/{name}.json", {
        "variant": name, "overrides": c.ablations[name], "ablation": p.ablation,
        "projector_activation": p.projector_activation, "mode": p.mode, "decoder": p.decoder,
        "backbone": p.backbone.model_path, "train_pairs": fit.examples, "epochs": p.epochs,
        "trainable_parameters": fit.trainable_parameters, "final_loss": round(fit.curve[-1].loss, 5),
        "seconds": round(fit.seconds, 1), **result.metrics,
    })


if __name__ == "__main__":
    run_stage(main)
