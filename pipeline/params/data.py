"""The data stages' sections of params.yaml: ``ingest``, ``split`` and ``qa`` (with its
optional LLM ``paraphrase``)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from pipeline.params.base import FieldError, Section


class IngestParams(Section):
    documents_dir: str                 # one <PRODUCT>.md process sheet per product


class SplitParams(Section):
    test_products: list[str]           # held-out products: their whole graphs are the test set
    subgraphs: Annotated[int, Field(ge=0)]           # random contiguous step runs cut from the training graphs
    min_steps: Annotated[int, Field(ge=1)]           # shortest subgraph, in steps
    max_steps: int                                   # longest subgraph, in steps (>= min_steps)
    random_graphs_per_level: Annotated[int, Field(ge=0)]  # random graphs at step level and at operation level
    random_min_steps: Annotated[int, Field(ge=1)]    # size range of a random graph, in steps ...
    random_max_steps: int                            # ... (>= random_min_steps)

    @model_validator(mode="after")
    def _step_ranges(self) -> SplitParams:
        if self.max_steps < self.min_steps:
            raise FieldError("max_steps", f"must be >= min_steps ({self.min_steps}), got {self.max_steps}")
        if self.random_max_steps < self.random_min_steps:
            raise FieldError("random_max_steps",
                             f"must be >= random_min_steps ({self.random_min_steps}), got {self.random_max_steps}")
        return self


class ParaphraseParams(Section):
    enabled: bool                      # paraphrase training questions with an LLM (off by default)
    base_url: str                      # any OpenAI-compatible chat endpoint
    model: str
    api_key_env: str                   # name of the env var holding the key (never logged)
    timeout_s: Annotated[float, Field(gt=0)]


class QAParams(Section):
    train_pairs: Annotated[int, Field(ge=0)]             # training QA pairs over training graphs + subgraphs
    holdout_fraction: Annotated[float, Field(ge=0, lt=1)]  # share of each category's templates never trained on
    test_questions_per_graph: Annotated[int, Field(ge=1)] | None    # null: every fact of every held-out product
    random_questions_per_graph: Annotated[int, Field(ge=1)] | None  # per random graph (null: every fact)
    paraphrase: ParaphraseParams
