# The AssemMate pipeline. Each stage is a thin script in stages/ (logic in pipeline/);
# knobs are in params.yaml. `dvc repro` reruns only what changed; `dvc metrics show`
# prints the stage summaries in reports/.
stages:
  ingest:
    cmd: python stages/ingest.py
    deps:
      - stages/ingest.py
      - pipeline/graphs
      - pipeline/orchestration.py
      - pipeline/config.py
      - pipeline/io.py
      - pipeline/errors.py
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
      - pipeline/graphs
      - pipeline/orchestration.py
      - pipeline/config.py
      - pipeline/io.py
      - pipeline/errors.py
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
      - pipeline/qa
      - pipeline/graphs
      - pipeline/metrics.py
      - pipeline/orchestration.py
      - pipeline/config.py
      - pipeline/io.py
      - pipeline/errors.py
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
      - pipeline/encoders
      - pipeline/graphs
      - pipeline/orchestration.py
      - pipeline/config.py
      - pipeline/io.py
      - pipeline/errors.py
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
      - pipeline/encoders
      - pipeline/graphs
      - pipeline/orchestration.py
      - pipeline/config.py
      - pipeline/io.py
      - pipeline/errors.py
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
      - pipeline/alignment
      - pipeline/encoders
      - pipeline/graphs
      - pipeline/qa/mentions.py
      - pipeline/orchestration.py
      - pipeline/config.py
      - pipeline/io.py
      - pipeline/errors.py
      - pipeline/metrics.py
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
      - pipeline/alignment
      - pipeline/encoders
      - pipeline/graphs
      - pipeline/qa/mentions.py
      - pipeline/orchestration.py
      - pipeline/config.py
      - pipeline/io.py
      - pipeline/errors.py
      - pipeline/metrics.py
      - models/qa
      - data/qa/test.json
      - data/qa/random.json
      - data/graphs
      - data/random_graphs
    params:
      - align.device
    outs:
      - reports/predictions
    metrics:
      - reports/qa_metrics.json:
          cache: false
