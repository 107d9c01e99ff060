"""DVC stage `zero_shot`: the paper's frozen Text Triple baseline on a real pretrained LM
(comparison.zero_shot.backbone, SmolLM2-135M-Instruct by default), nothing trained, scored
on a seeded comparison sample -> reports/comparison/zero_shot.json and its predictions in
reports/comparison/zero_shot/."""

from pipeline.baselines.flows import baseline_flow, write_baseline
from pipeline.orchestration import run_stage
from pipeline.params import load_params
from pipeline.params.align import with_overrides

METHOD = "text_triple"       # frozen and generating, it trains nothing


def main() -> None:
    params = load_params()
    c, z, paths = params.comparison, params.comparison.zero_shot, params.paths
    align = with_overrides(params.align, {"backbone": z.backbone.model_dump(), "decoder": "generate",
                                          "constrain_generation": True, "max_answer_tokens": z.max_answer_tokens},
                           prefix="comparison.zero_shot")
    comparison = c.model_copy(update={"test_questions": z.test_questions, "random_questions": z.random_questions})
    result = baseline_flow(METHOD, paths.comparison_train, paths.qa_files(), paths.graph_dirs,
                           params.ingest.documents_dir, align, comparison, params.scoring, params.seed, chat=True)
    write_baseline(result, 0, paths.zero_shot, paths.zero_shot_report,
                   {"method": f"{METHOD}_zero_shot", "backbone": z.backbone.model_path,
                    "retrieval_tokens": c.retrieval_tokens, "max_answer_tokens": z.max_answer_tokens})


if __name__ == "__main__":
    run_stage(main)
