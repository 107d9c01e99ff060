# The AssemMate pipeline. Each stage is a thin script in stages/ (logic in pipeline/);
# knobs are in params.yaml. `dvc repro` reruns only what changed; `dvc metrics show`
# prints the stage summaries in reports/.
stages:
  ingest:
    cmd: python stages/ingest.py
    deps:
      - stages/ingest.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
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
      - data/documents
    params:
      - ingest
    outs:
      - data/graphs
      - data/triples.parquet
      - data/products.json
    metrics:
      - reports/ingest.json:
          cache: false

  split:
    cmd: python stages/split.py
    deps:
      - stages/split.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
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
      - data/graphs
    params:
      - seed
      - split
    outs:
      - data/subgraphs
      - data/random_graphs
      - data/splits.json
    metrics:
      - reports/split.json:
          cache: false

  qa:
    cmd: python stages/qa.py
    deps:
      - stages/qa.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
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
      - pipeline/qa/synthesis.py
      - pipeline/qa/templates.py
      - data/graphs
      - data/subgraphs
      - data/random_graphs
      - data/splits.json
    params:
      - seed
      - qa
    outs:
      - data/qa
    metrics:
      - reports/qa.json:
          cache: false

  text_encoder:
    cmd: python stages/text_encoder.py
    deps:
      - stages/text_encoder.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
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
      - data/graphs
      - data/subgraphs
      - data/random_graphs
    params:
      - seed
      - text_encoder
    outs:
      - data/embeddings/semantic
    metrics:
      - reports/text_encoder.json:
          cache: false

  graph_encoder:
    cmd: python stages/graph_encoder.py
    deps:
      - stages/graph_encoder.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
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
      - data/graphs
      - data/subgraphs
      - data/random_graphs
      - data/splits.json
      - data/embeddings/semantic
    params:
      - seed
      - graph_encoder
    outs:
      - models/graph_encoder
      - data/embeddings/structural
    metrics:
      - reports/graph_encoder.json:
          cache: false
    plots:
      - reports/graph_encoder_loss.csv:
          x: epoch
          cache: false

  align:
    cmd: python stages/align.py
    deps:
      - stages/align.py
      - pipeline/__init__.py
      - pipeline/alignment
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
      - pipeline/qa/__init__.py
      - pipeline/qa/mentions.py
      - pipeline/qa/sampling.py
      - data/qa/train.json
      - data/graphs
      - data/subgraphs
      - data/random_graphs
      - data/embeddings/semantic
      - models/graph_encoder
    params:
      - seed
      - align
      - text_encoder
      - parallel.align_processes
    outs:
      - models/qa
    metrics:
      - reports/align.json:
          cache: false
    plots:
      - reports/align_curve.csv:
          x: epoch
          y: loss
          cache: false

  evaluate:
    cmd: python stages/evaluate.py
    deps:
      - stages/evaluate.py
      - pipeline/__init__.py
      - pipeline/alignment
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
      - pipeline/qa/__init__.py
      - pipeline/qa/mentions.py
      - pipeline/qa/sampling.py
      - models/qa
      - data/qa/test.json
      - data/qa/random.json
      - data/graphs
      - data/random_graphs
    params:
      - align.device
      - scoring
      - parallel.task_runner
      - parallel.dask_address
      - parallel.dask_workers
    outs:
      - reports/predictions
    metrics:
      - reports/qa_metrics.json:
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
      - data/qa/train.json
    params:
      - seed
      - comparison.train_pairs
    outs:
      - data/comparison/train.json

  baseline:
    foreach: [text_triple, text_triple_lora, document, document_lora]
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
        - pipeline/qa/__init__.py
        - pipeline/qa/mentions.py
        - pipeline/qa/sampling.py
        - data/documents
        - data/comparison/train.json
        - data/qa/test.json
        - data/qa/random.json
        - data/graphs
        - data/subgraphs
        - data/random_graphs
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
        - reports/comparison/baselines/${item}
      metrics:
        - reports/comparison/baselines/${item}.json:
            cache: false

  ablate:
    foreach: ${comparison.ablations}     # one stage a variant: ablate@full, ablate@no_gcn, ...
    do:
      cmd: python stages/ablate.py ${key}
      deps:
        - stages/ablate.py
        - pipeline/__init__.py
        - pipeline/alignment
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
        - pipeline/qa/__init__.py
        - pipeline/qa/mentions.py
        - pipeline/qa/sampling.py
        - data/comparison/train.json
        - data/qa/test.json
        - data/qa/random.json
        - data/graphs
        - data/subgraphs
        - data/random_graphs
        - data/embeddings/semantic
        - models/graph_encoder
      params:
        - seed
        - align
        - comparison.epochs
        - comparison.test_questions
        - comparison.random_questions
        - comparison.ablations.${key}
        - scoring
      outs:
        - reports/comparison/ablations/${key}
      metrics:
        - reports/comparison/ablations/${key}.json:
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
      - pipeline/alignment/projectors.py
      - pipeline/baselines/__init__.py
      - pipeline/baselines/model.py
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
      - pipeline/graphs/schema.py
      - pipeline/grasping/__init__.py
      - pipeline/grasping/choices.py
      - pipeline/io.py
      - pipeline/metrics.py
      - pipeline/orchestration.py
      - pipeline/params
      - pipeline/qa/__init__.py
      - pipeline/qa/mentions.py
      - pipeline/qa/sampling.py
      - pipeline/reporting/__init__.py
      - pipeline/reporting/comparison.py
      - pipeline/reporting/plots.py
      - pipeline/reporting/provenance.py
      - data/qa/test.json
      - data/qa/random.json
      - reports/align.json
      - reports/predictions
      - reports/comparison/baselines/text_triple.json
      - reports/comparison/baselines/text_triple_lora.json
      - reports/comparison/baselines/document.json
      - reports/comparison/baselines/document_lora.json
      - reports/comparison/ablations/full.json
      - reports/comparison/ablations/no_gcn.json
      - reports/comparison/ablations/no_relation.json
      - reports/comparison/ablations/no_entity.json
      - reports/comparison/ablations/softmax.json    # one line a key of comparison.ablations
    params:
      - seed
      - align.backbone
      - align.device
      - align.decoder
      - align.epochs
      - comparison.test_questions
      - comparison.random_questions
      - comparison.ablations
    outs:
      - reports/comparison.md:
          cache: false
    metrics:
      - reports/comparison.json:
          cache: false
    plots:
      - reports/comparison/plots/scores.png:
          cache: false
      - reports/comparison/plots/latency.png:
          cache: false

  # The vision half: procedural object models, SAPIEN stacked scenes, YOLO11-seg detector.
  objects:
    cmd: python stages/objects.py
    deps:
      - stages/objects.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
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
      - data/graphs
    outs:
      - data/objects
    metrics:
      - reports/objects.json:
          cache: false

  scenes:
    cmd: python stages/scenes.py
    deps:
      - stages/scenes.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/distributed/task_runners.py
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
      - pipeline/vision/__init__.py
      - pipeline/vision/catalogue.py
      - pipeline/vision/dataset.py
      - pipeline/vision/enhance.py
      - pipeline/vision/labels.py
      - pipeline/vision/objects.py
      - pipeline/vision/offline.py
      - pipeline/vision/primitives.py
      - pipeline/vision/scene.py
      - pipeline/vision/scene_flow.py
      - pipeline/vision/shapes.py
      - pipeline/vision/vulkan.py
      - data/objects
    params:
      - seed
      - scenes
      - parallel.task_runner
      - parallel.dask_address
      - parallel.dask_workers
    outs:
      - data/scenes
      - reports/scenes:
          cache: false
    metrics:
      - reports/scenes.json:
          cache: false

  detector:
    cmd: python stages/detector.py
    deps:
      - stages/detector.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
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
      - pipeline/vision/__init__.py
      - pipeline/vision/detector.py
      - pipeline/vision/detector_flow.py
      - pipeline/vision/enhance.py
      - pipeline/vision/offline.py
      - data/scenes
    params:
      - seed
      - detector
      - scenes.enhanced_examples
    outs:
      - models/detector
      - reports/detector:
          cache: false
    metrics:
      - reports/detector.json:
          cache: false
    plots:
      - reports/detector_curve.csv:     # every column (losses, box and mask mAP) by epoch
          cache: false
          x: epoch

  grasp:
    cmd: python stages/grasp.py
    deps:
      - stages/grasp.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
      - pipeline/distributed/__init__.py
      - pipeline/distributed/choices.py
      - pipeline/distributed/task_runners.py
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
      - pipeline/vision/__init__.py
      - pipeline/vision/catalogue.py
      - pipeline/vision/detector.py
      - pipeline/vision/enhance.py
      - pipeline/vision/objects.py
      - pipeline/vision/offline.py
      - pipeline/vision/primitives.py
      - pipeline/vision/scene.py
      - pipeline/vision/shapes.py
      - pipeline/vision/vulkan.py
      - data/objects
      - data/scenes
      - models/detector
      - reports/predictions/test.json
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
    outs:
      - reports/grasp:
          cache: false
    metrics:
      - reports/grasp_metrics.json:
          cache: false

  # One page for the whole run (reports/index.html, self-contained) and its Markdown twin.
  report:
    cmd: python stages/report.py
    deps:
      - stages/report.py
      - pipeline/__init__.py
      - pipeline/alignment/__init__.py
      - pipeline/alignment/choices.py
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
      - reports/align.json
      - reports/align_curve.csv
      - reports/graph_encoder_loss.csv
      - reports/qa_metrics.json
      - reports/predictions/test.json
      - reports/comparison.md
      - reports/comparison/plots/scores.png
      - reports/comparison/plots/latency.png
      - reports/scenes.json
      - reports/scenes
      - reports/detector.json
      - reports/detector_curve.csv
      - reports/detector
      - reports/grasp_metrics.json
      - reports/grasp
    params:
      - align.device
    outs:
      - reports/README.md:
          cache: false
      - reports/index.html:
          cache: false
      - reports/plots:
          cache: false
