# The AssemMate pipeline. Each stage is a thin script in stages/ (logic in pipeline/);
# knobs are in params.yaml, and so is every data path (its `paths:` section, used here as
# ${paths.KEY}; never listed under a stage's params: the interpolated stage changes with it).
# `dvc repro` reruns only what changed; `dvc metrics show` prints the stage summaries in reports/.
stages:
  ingest:
    cmd: python stages/ingest.py
    deps:
      - stages/ingest.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/encoders/__init__.py
      - pipeline/encoders/choices.py
      - pipeline/errors.py
      - pipeline/graphs
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/orchestration.py
      - pipeline/params
      - ${ingest.documents_dir}
    params:
      - ingest
    outs:
      - ${paths.graphs}
      - ${paths.triples}
      - ${paths.products}
    metrics:
      - ${paths.ingest_report}:
          cache: false

  split:
    cmd: python stages/split.py
    deps:
      - stages/split.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/encoders/__init__.py
      - pipeline/encoders/choices.py
      - pipeline/errors.py
      - pipeline/graphs/__init__.py
      - pipeline/graphs/document.py
      - pipeline/graphs/flows.py
      - pipeline/graphs/graph.py
      - pipeline/graphs/random_graphs.py
      - pipeline/graphs/schema.py
      - pipeline/graphs/store.py
      - pipeline/graphs/subgraphs.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/orchestration.py
      - pipeline/params
      - ${paths.graphs}
    params:
      - seed
      - split
    outs:
      - ${paths.subgraphs}
      - ${paths.random_graphs}
      - ${paths.splits}
    metrics:
      - ${paths.split_report}:
          cache: false

  qa:
    cmd: python stages/qa.py
    deps:
      - stages/qa.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/encoders/__init__.py
      - pipeline/encoders/choices.py
      - pipeline/errors.py
      - pipeline/graphs/__init__.py
      - pipeline/graphs/graph.py
      - pipeline/graphs/schema.py
      - pipeline/graphs/store.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/metrics.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/qa/__init__.py
      - pipeline/qa/facts.py
      - pipeline/qa/flows.py
      - pipeline/qa/mentions.py
      - pipeline/qa/paraphrase.py
      - pipeline/qa/shop_floor.py
      - pipeline/qa/synthesis.py
      - pipeline/qa/templates.py
      - ${paths.graphs}
      - ${paths.subgraphs}
      - ${paths.random_graphs}
      - ${paths.splits}
    params:
      - seed
      - qa
    outs:
      - ${paths.qa}
    metrics:
      - ${paths.qa_report}:
          cache: false

  text_encoder:
    cmd: python stages/text_encoder.py
    deps:
      - stages/text_encoder.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/encoders/__init__.py
      - pipeline/encoders/choices.py
      - pipeline/encoders/compgcn.py
      - pipeline/encoders/flows.py
      - pipeline/encoders/link_prediction.py
      - pipeline/encoders/store.py
      - pipeline/encoders/text.py
      - pipeline/encoders/vocabulary.py
      - pipeline/errors.py
      - pipeline/graphs/__init__.py
      - pipeline/graphs/graph.py
      - pipeline/graphs/schema.py
      - pipeline/graphs/store.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/reproducibility.py
      - ${paths.graphs}
      - ${paths.subgraphs}
      - ${paths.random_graphs}
    params:
      - seed
      - text_encoder
    outs:
      - ${paths.semantic}
    metrics:
      - ${paths.text_encoder_report}:
          cache: false

  graph_encoder:
    cmd: python stages/graph_encoder.py
    deps:
      - stages/graph_encoder.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/encoders/__init__.py
      - pipeline/encoders/checkpoint.py
      - pipeline/encoders/choices.py
      - pipeline/encoders/compgcn.py
      - pipeline/encoders/flows.py
      - pipeline/encoders/link_prediction.py
      - pipeline/encoders/store.py
      - pipeline/encoders/text.py
      - pipeline/encoders/vocabulary.py
      - pipeline/errors.py
      - pipeline/graphs/__init__.py
      - pipeline/graphs/graph.py
      - pipeline/graphs/schema.py
      - pipeline/graphs/store.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/reproducibility.py
      - ${paths.graphs}
      - ${paths.subgraphs}
      - ${paths.random_graphs}
      - ${paths.splits}
      - ${paths.semantic}
    params:
      - seed
      - graph_encoder
    outs:
      - ${paths.graph_encoder}
      - ${paths.structural}
    metrics:
      - ${paths.graph_encoder_report}:
          cache: false
    plots:
      - ${paths.graph_encoder_loss}:
          x: epoch
          cache: false

  align:
    cmd: python stages/align.py
    deps:
      - stages/align.py
      - pipeline/__init__.py
      - pipeline/alignment
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed
      - pipeline/encoders/__init__.py
      - pipeline/encoders/checkpoint.py
      - pipeline/encoders/choices.py
      - pipeline/encoders/compgcn.py
      - pipeline/encoders/link_prediction.py
      - pipeline/encoders/store.py
      - pipeline/encoders/text.py
      - pipeline/encoders/tokens.py
      - pipeline/encoders/vocabulary.py
      - pipeline/errors.py
      - pipeline/graphs/__init__.py
      - pipeline/graphs/graph.py
      - pipeline/graphs/schema.py
      - pipeline/graphs/store.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/metrics.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/progress.py
      - pipeline/qa/__init__.py
      - pipeline/qa/facts.py
      - pipeline/qa/mentions.py
      - pipeline/qa/sampling.py
      - pipeline/reproducibility.py
      - ${paths.qa}/train.json
      - ${paths.graphs}
      - ${paths.subgraphs}
      - ${paths.random_graphs}
      - ${paths.semantic}
      - ${paths.graph_encoder}
    params:
      - seed
      - align
      - text_encoder
      - parallel.align_processes
    outs:
      - ${paths.qa_model}
    metrics:
      - ${paths.align_report}:
          cache: false
    plots:
      - ${paths.align_curve}:
          x: epoch
          y: loss
          cache: false

  evaluate:
    cmd: python stages/evaluate.py
    deps:
      - stages/evaluate.py
      - pipeline/__init__.py
      - pipeline/alignment
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed
      - pipeline/encoders/__init__.py
      - pipeline/encoders/checkpoint.py
      - pipeline/encoders/choices.py
      - pipeline/encoders/compgcn.py
      - pipeline/encoders/link_prediction.py
      - pipeline/encoders/store.py
      - pipeline/encoders/text.py
      - pipeline/encoders/tokens.py
      - pipeline/encoders/vocabulary.py
      - pipeline/errors.py
      - pipeline/graphs/__init__.py
      - pipeline/graphs/graph.py
      - pipeline/graphs/schema.py
      - pipeline/graphs/store.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/metrics.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/progress.py
      - pipeline/qa/__init__.py
      - pipeline/qa/facts.py
      - pipeline/qa/files.py
      - pipeline/qa/handwritten.py
      - pipeline/qa/mentions.py
      - pipeline/qa/sampling.py
      - pipeline/reproducibility.py
      - ${paths.qa_model}
      - ${paths.qa}/test.json
      - ${paths.qa}/random.json
      - ${paths.handwritten}
      - ${paths.graphs}
      - ${paths.random_graphs}
    params:
      - align.device
      - scoring
      - split.test_products
      - parallel.task_runner
      - parallel.dask_address
      - parallel.dask_workers
    outs:
      - ${paths.predictions}
    metrics:
      - ${paths.qa_metrics}:
          cache: false

  # The paper's comparison (reports/comparison.md): text-knowledge baselines and ablations of
  # our model, trained on the comparison budget and scored on the same question sample.
  comparison_train:
    cmd: python stages/comparison_train.py
    deps:
      - stages/comparison_train.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/encoders/__init__.py
      - pipeline/encoders/choices.py
      - pipeline/errors.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/qa/__init__.py
      - pipeline/qa/sampling.py
      - ${paths.qa}/train.json
    params:
      - seed
      - comparison.train_pairs
    outs:
      - ${paths.comparison_train}

  baseline:
    foreach: ${comparison.baselines}    # one stage a method: baseline@text_triple, baseline@document, ...
    do:
      cmd: python stages/baseline.py ${item}
      deps:
        - stages/baseline.py
        - pipeline/__init__.py
        - pipeline/alignment
        - pipeline/baselines
        - pipeline/distributed
        - pipeline/encoders/__init__.py
        - pipeline/encoders/checkpoint.py
        - pipeline/encoders/choices.py
        - pipeline/encoders/compgcn.py
        - pipeline/encoders/link_prediction.py
        - pipeline/encoders/store.py
        - pipeline/encoders/text.py
        - pipeline/encoders/tokens.py
        - pipeline/encoders/vocabulary.py
        - pipeline/errors.py
        - pipeline/graphs/__init__.py
        - pipeline/graphs/graph.py
        - pipeline/graphs/schema.py
        - pipeline/graphs/store.py
        - pipeline/grasping/__init__.py
        - pipeline/grasping/choices.py
        - pipeline/io.py
        - pipeline/metrics.py
        - pipeline/orchestration.py
        - pipeline/params
        - pipeline/progress.py
        - pipeline/qa/__init__.py
        - pipeline/qa/facts.py
        - pipeline/qa/mentions.py
        - pipeline/qa/sampling.py
        - pipeline/reproducibility.py
        - ${ingest.documents_dir}
        - ${paths.comparison_train}
        - ${paths.qa}/test.json
        - ${paths.qa}/random.json
        - ${paths.graphs}
        - ${paths.subgraphs}
        - ${paths.random_graphs}
      params:
        - seed
        - align
        - comparison.epochs
        - comparison.test_questions
        - comparison.random_questions
        - comparison.retrieval_tokens
        - comparison.lora
        - scoring
        - ingest.documents_dir
      outs:
        - ${paths.baselines}/${item}
      metrics:
        - ${paths.baselines}/${item}.json:
            cache: false

  ablate:
    foreach: ${comparison.ablations}     # one stage a variant: ablate@full, ablate@no_gcn, ...
    do:
      cmd: python stages/ablate.py ${key}
      deps:
        - stages/ablate.py
        - pipeline/__init__.py
        - pipeline/alignment
        - pipeline/baselines/__init__.py
        - pipeline/baselines/choices.py
        - pipeline/distributed
        - pipeline/encoders/__init__.py
        - pipeline/encoders/checkpoint.py
        - pipeline/encoders/choices.py
        - pipeline/encoders/compgcn.py
        - pipeline/encoders/link_prediction.py
        - pipeline/encoders/store.py
        - pipeline/encoders/text.py
        - pipeline/encoders/tokens.py
        - pipeline/encoders/vocabulary.py
        - pipeline/errors.py
        - pipeline/graphs/__init__.py
        - pipeline/graphs/graph.py
        - pipeline/graphs/schema.py
        - pipeline/graphs/store.py
        - pipeline/grasping/__init__.py
        - pipeline/grasping/choices.py
        - pipeline/io.py
        - pipeline/metrics.py
        - pipeline/orchestration.py
        - pipeline/params
        - pipeline/progress.py
        - pipeline/qa/__init__.py
        - pipeline/qa/facts.py
        - pipeline/qa/mentions.py
        - pipeline/qa/sampling.py
        - pipeline/reproducibility.py
        - ${paths.comparison_train}
        - ${paths.qa}/test.json
        - ${paths.qa}/random.json
        - ${paths.graphs}
        - ${paths.subgraphs}
        - ${paths.random_graphs}
        - ${paths.semantic}
        - ${paths.graph_encoder}
      params:
        - seed
        - align
        - comparison.epochs
        - comparison.test_questions
        - comparison.random_questions
        - comparison.ablations.${key}
        - scoring
      outs:
        - ${paths.ablations}/${key}
      metrics:
        - ${paths.ablations}/${key}.json:
            cache: false

  efficiency:
    foreach: ${comparison.efficiency.shares}   # one stage a point: efficiency@quarter, efficiency@half
    do:
      cmd: python stages/efficiency.py ${key}
      deps:
        - stages/efficiency.py
        - pipeline/__init__.py
        - pipeline/alignment
        - pipeline/baselines
        - pipeline/distributed
        - pipeline/encoders/__init__.py
        - pipeline/encoders/checkpoint.py
        - pipeline/encoders/choices.py
        - pipeline/encoders/compgcn.py
        - pipeline/encoders/link_prediction.py
        - pipeline/encoders/store.py
        - pipeline/encoders/text.py
        - pipeline/encoders/tokens.py
        - pipeline/encoders/vocabulary.py
        - pipeline/errors.py
        - pipeline/graphs/__init__.py
        - pipeline/graphs/graph.py
        - pipeline/graphs/schema.py
        - pipeline/graphs/store.py
        - pipeline/grasping/__init__.py
        - pipeline/grasping/choices.py
        - pipeline/io.py
        - pipeline/metrics.py
        - pipeline/orchestration.py
        - pipeline/params
        - pipeline/progress.py
        - pipeline/qa/__init__.py
        - pipeline/qa/facts.py
        - pipeline/qa/mentions.py
        - pipeline/qa/sampling.py
        - pipeline/reproducibility.py
        - ${paths.qa}/train.json
        - ${paths.qa}/test.json
        - ${paths.graphs}
        - ${paths.subgraphs}
        - ${paths.random_graphs}
        - ${paths.semantic}
        - ${paths.graph_encoder}
        - ${ingest.documents_dir}
      params:
        - seed
        - align
        - comparison.epochs
        - comparison.test_questions
        - comparison.retrieval_tokens
        - comparison.lora
        - comparison.ablations.full
        - comparison.train_pairs
        - comparison.efficiency.baseline
        - comparison.efficiency.shares.${key}
        - scoring
        - ingest.documents_dir
      metrics:
        - ${paths.efficiency}/${key}.json:
            cache: false

  keyword_rule:       # the simplest rule that could answer (no training), on evaluate's sets
    cmd: python stages/keyword_rule.py
    deps:
      - stages/keyword_rule.py
      - pipeline/__init__.py
      - pipeline/alignment
      - pipeline/baselines
      - pipeline/distributed
      - pipeline/encoders/__init__.py
      - pipeline/encoders/checkpoint.py
      - pipeline/encoders/choices.py
      - pipeline/encoders/compgcn.py
      - pipeline/encoders/link_prediction.py
      - pipeline/encoders/store.py
      - pipeline/encoders/text.py
      - pipeline/encoders/tokens.py
      - pipeline/encoders/vocabulary.py
      - pipeline/errors.py
      - pipeline/graphs/__init__.py
      - pipeline/graphs/graph.py
      - pipeline/graphs/schema.py
      - pipeline/graphs/store.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/metrics.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/progress.py
      - pipeline/qa/__init__.py
      - pipeline/qa/facts.py
      - pipeline/qa/files.py
      - pipeline/qa/handwritten.py
      - pipeline/qa/mentions.py
      - pipeline/qa/sampling.py
      - pipeline/reproducibility.py
      - ${paths.qa}/test.json
      - ${paths.qa}/random.json
      - ${paths.handwritten}
      - ${paths.graphs}
      - ${paths.subgraphs}
      - ${paths.random_graphs}
    params:
      - align.fuzzy_cutoff
      - scoring
      - split.test_products
    outs:
      - ${paths.baselines}/keyword_rule
    metrics:
      - ${paths.baselines}/keyword_rule.json:
          cache: false

  zero_shot:     # the paper's frozen Text Triple baseline on a real pretrained LM (SmolLM2-135M-Instruct)
    cmd: python stages/zero_shot.py
    deps:
      - stages/zero_shot.py
      - pipeline/__init__.py
      - pipeline/alignment
      - pipeline/baselines
      - pipeline/distributed
      - pipeline/encoders/__init__.py
      - pipeline/encoders/checkpoint.py
      - pipeline/encoders/choices.py
      - pipeline/encoders/compgcn.py
      - pipeline/encoders/link_prediction.py
      - pipeline/encoders/store.py
      - pipeline/encoders/text.py
      - pipeline/encoders/tokens.py
      - pipeline/encoders/vocabulary.py
      - pipeline/errors.py
      - pipeline/graphs/__init__.py
      - pipeline/graphs/graph.py
      - pipeline/graphs/schema.py
      - pipeline/graphs/store.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/metrics.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/progress.py
      - pipeline/qa/__init__.py
      - pipeline/qa/facts.py
      - pipeline/qa/mentions.py
      - pipeline/qa/sampling.py
      - pipeline/reproducibility.py
      - ${paths.qa}/test.json
      - ${paths.qa}/random.json
      - ${paths.graphs}
      - ${paths.subgraphs}
      - ${paths.random_graphs}
    params:                 # of align only what a frozen text baseline reads (the rest is overridden or unused)
      - seed
      - align.fuzzy_cutoff
      - align.device
      - comparison.retrieval_tokens
      - comparison.zero_shot
      - scoring
    outs:
      - ${paths.zero_shot}
    metrics:
      - ${paths.zero_shot_report}:
          cache: false

  compare:
    cmd: python stages/compare.py
    deps:
      - stages/compare.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/backbone.py
      - pipeline/alignment/choices.py
      - pipeline/alignment/context.py
      - pipeline/alignment/data.py
      - pipeline/alignment/generation.py
      - pipeline/alignment/inference.py
      - pipeline/alignment/linking.py
      - pipeline/alignment/model.py
      - pipeline/alignment/pointer.py
      - pipeline/alignment/program.py
      - pipeline/alignment/projectors.py
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/encoders/__init__.py
      - pipeline/encoders/choices.py
      - pipeline/encoders/compgcn.py
      - pipeline/encoders/link_prediction.py
      - pipeline/encoders/text.py
      - pipeline/encoders/tokens.py
      - pipeline/encoders/vocabulary.py
      - pipeline/errors.py
      - pipeline/graphs/__init__.py
      - pipeline/graphs/graph.py
      - pipeline/graphs/random_graphs.py
      - pipeline/graphs/schema.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/metrics.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/progress.py
      - pipeline/qa/__init__.py
      - pipeline/qa/facts.py
      - pipeline/qa/mentions.py
      - pipeline/qa/sampling.py
      - pipeline/reporting/__init__.py
      - pipeline/reporting/comparison.py
      - pipeline/reporting/plots.py
      - pipeline/reporting/provenance.py
      - pipeline/reproducibility.py
      - ${paths.qa}/test.json
      - ${paths.qa}/random.json
      - ${paths.align_report}
      - ${paths.predictions}
      - ${paths.handwritten}
      - ${paths.baselines}                # every baseline@*, ablate@* and keyword_rule output
      - ${paths.ablations}
      - ${paths.efficiency}
      - ${paths.zero_shot_report}
    params:
      - seed
      - align.backbone
      - align.device
      - align.decoder
      - align.epochs
      - comparison.test_questions
      - comparison.random_questions
      - comparison.baselines
      - comparison.ablations
      - comparison.train_pairs
      - comparison.efficiency
      - comparison.zero_shot
    outs:
      - ${paths.comparison_markdown}:
          cache: false
    metrics:
      - ${paths.comparison_report}:
          cache: false
    plots:
      - ${paths.comparison_plots}/scores.png:
          cache: false
      - ${paths.comparison_plots}/latency.png:
          cache: false
      - ${paths.comparison_plots}/efficiency.png:
          cache: false

  # The vision half: procedural object models, SAPIEN stacked scenes, YOLO11-seg detector.
  objects:
    cmd: python stages/objects.py
    deps:
      - stages/objects.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/encoders/__init__.py
      - pipeline/encoders/choices.py
      - pipeline/errors.py
      - pipeline/graphs/__init__.py
      - pipeline/graphs/graph.py
      - pipeline/graphs/schema.py
      - pipeline/graphs/store.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/vision/__init__.py
      - pipeline/vision/catalogue.py
      - pipeline/vision/objects.py
      - pipeline/vision/primitives.py
      - pipeline/vision/shapes.py
      - ${paths.graphs}
    outs:
      - ${paths.objects}
    metrics:
      - ${paths.objects_report}:
          cache: false

  scenes:
    cmd: python stages/scenes.py
    deps:
      - stages/scenes.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/distributed/fan_out.py
      - pipeline/encoders/__init__.py
      - pipeline/encoders/choices.py
      - pipeline/errors.py
      - pipeline/graphs/__init__.py
      - pipeline/graphs/graph.py
      - pipeline/graphs/schema.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/progress.py
      - pipeline/vision/__init__.py
      - pipeline/vision/catalogue.py
      - pipeline/vision/dataset.py
      - pipeline/vision/enhance.py
      - pipeline/vision/labels.py
      - pipeline/vision/layout.py
      - pipeline/vision/objects.py
      - pipeline/vision/offline.py
      - pipeline/vision/primitives.py
      - pipeline/vision/scene.py
      - pipeline/vision/scene_flow.py
      - pipeline/vision/shapes.py
      - pipeline/vision/vulkan.py
      - pipeline/vision/world.py
      - ${paths.objects}
    params:
      - seed
      - scenes
      - parallel.task_runner
      - parallel.dask_address
      - parallel.dask_workers
    outs:
      - ${paths.scenes}
      - ${paths.scene_examples}:
          cache: false
    metrics:
      - ${paths.scenes_report}:
          cache: false

  detector:
    cmd: python stages/detector.py
    deps:
      - stages/detector.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/encoders/__init__.py
      - pipeline/encoders/choices.py
      - pipeline/errors.py
      - pipeline/graphs/__init__.py
      - pipeline/graphs/graph.py
      - pipeline/graphs/schema.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/progress.py
      - pipeline/vision/__init__.py
      - pipeline/vision/box_masks.py
      - pipeline/vision/catalogue.py
      - pipeline/vision/classifier.py
      - pipeline/vision/crops.py
      - pipeline/vision/depth_proposals.py
      - pipeline/vision/detector.py
      - pipeline/vision/detector_base.py
      - pipeline/vision/detector_flow.py
      - pipeline/vision/enhance.py
      - pipeline/vision/labels.py
      - pipeline/vision/layout.py
      - pipeline/vision/mask_scoring.py
      - pipeline/vision/offline.py
      - ${paths.objects}
      - ${paths.scenes}
    params:
      - seed
      - detector
      - scenes.enhanced_examples
    outs:
      - ${paths.detector}
      - ${paths.detector_examples}:
          cache: false
    metrics:
      - ${paths.detector_report}:
          cache: false
    plots:
      - ${paths.detector_curve}:     # every column (losses, box and mask mAP) by epoch
          cache: false
          x: epoch

  grasp:
    cmd: python stages/grasp.py
    deps:
      - stages/grasp.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/distributed/fan_out.py
      - pipeline/encoders/__init__.py
      - pipeline/encoders/choices.py
      - pipeline/errors.py
      - pipeline/graphs/__init__.py
      - pipeline/graphs/graph.py
      - pipeline/graphs/schema.py
      - pipeline/grasping
      - pipeline/io.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/progress.py
      - pipeline/vision/__init__.py
      - pipeline/vision/box_masks.py
      - pipeline/vision/catalogue.py
      - pipeline/vision/classifier.py
      - pipeline/vision/crops.py
      - pipeline/vision/depth_proposals.py
      - pipeline/vision/detector.py
      - pipeline/vision/detector_base.py
      - pipeline/vision/enhance.py
      - pipeline/vision/labels.py
      - pipeline/vision/mask_scoring.py
      - pipeline/vision/offline.py
      - pipeline/vision/primitives.py
      - pipeline/vision/shapes.py
      - pipeline/vision/vulkan.py
      - pipeline/vision/world.py
      - ${paths.objects}
      - ${paths.scenes}
      - ${paths.detector}
      - ${paths.predictions}/test.json
    params:
      - seed
      - grasp
      - parallel.task_runner
      - parallel.dask_address
      - parallel.dask_workers
      - scenes.tray_mm
      - scenes.image_width
      - scenes.image_height
      - scenes.camera.fovy_deg
      - scenes.support_normal_deg
      - scenes.colour_jitter
      - scenes.lighting
      - scenes.shadows
    outs:
      - ${paths.grasp_episodes}:
          cache: false
    metrics:
      - ${paths.grasp_metrics}:
          cache: false

  # One page for the whole run (reports/index.html, self-contained) and its Markdown twin.
  report:
    cmd: python stages/report.py
    deps:
      - stages/report.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
      - pipeline/baselines/__init__.py
      - pipeline/baselines/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/encoders/__init__.py
      - pipeline/encoders/choices.py
      - pipeline/errors.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/reporting/__init__.py
      - pipeline/reporting/dvc_plots.py
      - pipeline/reporting/html_page.py
      - pipeline/reporting/provenance.py
      - pipeline/reporting/report_flow.py
      - pipeline/reporting/run_record.py
      - pipeline/reporting/run_report.py
      - ${paths.align_report}
      - ${paths.align_curve}
      - ${paths.graph_encoder_loss}
      - ${paths.qa_metrics}
      - ${paths.predictions}/test.json
      - ${paths.predictions}/handwritten.json
      - ${paths.comparison_markdown}
      - ${paths.comparison_plots}/scores.png
      - ${paths.comparison_plots}/latency.png
      - ${paths.scenes_report}
      - ${paths.scene_examples}
      - ${paths.detector_report}
      - ${paths.detector_curve}
      - ${paths.detector_examples}
      - ${paths.grasp_metrics}
      - ${paths.grasp_episodes}
    params:
      - align.device
    outs:
      - ${paths.report_markdown}:
          cache: false
      - ${paths.report_html}:
          cache: false
      - ${paths.report_plots}:
          cache: false
