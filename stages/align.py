"""DVC stage `align`: alignment tuning on data/qa/train.json -> models/qa/, reports/align.json
and the training curve reports/align_curve.csv.

With ``parallel.align_processes`` > 1 the stage relaunches itself under ``torchrun`` (one
process a core or GPU, data-parallel; docs/scaling.md) and rank 0 writes the outputs."""

from pipeline.distributed import data_parallel

data_parallel.separate_prefect_home()   # before pipeline.orchestration sets Prefect up

from pipeline.alignment.checkpoint import save_qa_model  # noqa: E402
from pipeline.alignment.flows import BaseStart, align_flow  # noqa: E402
from pipeline.io import atomic_write_json, atomic_write_text  # noqa: E402
from pipeline.orchestration import run_stage  # noqa: E402
from pipeline.params import load_params  # noqa: E402


def main() -> None:
    params = load_params()
    processes = params.parallel.align_processes
    if processes > 1 and not data_parallel.under_torchrun():
        data_parallel.launch(__file__, processes)
        return
    p, paths = params.align, params.paths
    world = data_parallel.current_world()
    if data_parallel.under_torchrun():
        world, device = data_parallel.init_from_environment(p.device)
        p = p.model_copy(update={"device": device})
    try:
        start = BaseStart(p.base.path, params.text_encoder) if p.init == "base" else None
        result = align_flow(paths.qa_file("train"), paths.graph_dirs, paths.semantic, paths.graph_encoder, p,
                            params.seed, start)
    finally:
        data_parallel.finish()
    if not world.is_main:
        return
    p = params.align       # as configured (a rank's cuda:N is not part of the model)
    save_qa_model(paths.qa_model, result.model, p, params.text_encoder, result.dictionary, result.semantic,
                  graph_encoder_dir=paths.graph_encoder, seed=params.seed, init=result.init,
                  trained_products=result.products)
    rows = ["epoch,loss,ce,penalty,choice_accuracy,seconds"]
    rows += [f"{s.epoch},{s.loss:.6f},{s.ce:.6f},{s.penalty:.6f},{s.accuracy:.4f},{s.seconds:.1f}"
             for s in result.curve]
    atomic_write_text(paths.align_curve, "\n".join(rows) + "\n")
    last = result.curve[-1]
    atomic_write_json(paths.align_report, {
        "mode": p.mode, "decoder": p.decoder, "backbone": p.backbone.model_path,
        "train_pairs": result.examples, "outside_context_budget": result.outside_budget,
        "mean_context_tokens": round(result.mean_context, 2),
        "trainable_parameters": result.trainable_parameters,
        "processes": world.size, "init": result.init,
        "final_loss": round(last.loss, 5), "final_choice_accuracy": round(last.accuracy, 4),
        "seconds": round(result.seconds, 1),
    })


if __name__ == "__main__":
    run_stage(main)
