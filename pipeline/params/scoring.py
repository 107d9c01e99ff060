"""The ``scoring`` section of params.yaml: how the evaluate, baseline@* and ablate@* stages
answer their question sets (:func:`pipeline.alignment.inference.score_records`)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from pipeline.params.base import Section


class ScoringParams(Section):
    batch_size: Annotated[int, Field(ge=1)]        # questions answered together (1: every question at batch 1)
    timed_questions: Annotated[int, Field(ge=1)] | None   # batch-1 latency sample per set (null: every question)
