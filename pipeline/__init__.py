"""AssemMate: assembly documents -> knowledge graphs -> graph-injected QA -> grasping.

One subpackage per concern:
  graphs     documents, the knowledge-graph schema, subgraphs and random graphs
  qa         question/answer synthesis from graphs
  encoders   semantic name encoder, CompGCN structural encoder, graph tokens
  alignment  graph-based QA on a frozen language model (in progress)
  metrics    the QA metrics of DESIGN.md (one module)
Stages in ``stages/`` are thin wrappers that read ``params.yaml`` and call these.
"""

__version__ = "0.1.0"
