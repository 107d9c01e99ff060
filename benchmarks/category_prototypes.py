"""Benchmark: how far the frozen backbone's own sentence embeddings tell a question's category.

A nearest-centroid classifier: each category's mean (normalised) sentence embedding over the
training questions (data/qa/train.json), then every test question's nearest mean. Prints its
category accuracy on seen and held-out templates of the held-out products and on the
hand-written set, and, beside the trained model's predictions (reports/predictions/test.json),
on how many of the model's single-hop misses it names the right category and on how many of
its hits it does not: the case for (or against) a prototype prior on the program decoder's
category choice. Needs a finished ``dvc repro``; run from the repository root:

    .venv/bin/python benchmarks/category_prototypes.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import torch  # noqa: E402
from sentence_transformers import SentenceTransformer  # noqa: E402

from pipeline.encoders.text import resolve_model_path  # noqa: E402
from pipeline.params import load_params  # noqa: E402


def main() -> int:
    params = load_params(REPO / "params.yaml")
    paths = params.paths
    read = lambda p: json.loads(Path(REPO / p).read_text(encoding="utf-8"))  # noqa: E731
    train, test, handwritten = read(paths.qa_file("train")), read(paths.qa_file("test")), read(paths.handwritten)
    model = SentenceTransformer(str(resolve_model_path(params.align.backbone.model_path)), device="cpu")

    def embed(records: list[dict]) -> torch.Tensor:       # [N, H], unit rows
        return torch.tensor(model.encode([r["input"] for r in records], batch_size=64, normalize_embeddings=True))

    e_train, e_test, e_hand = embed(train), embed(test), embed(handwritten)
    categories = sorted({r["category"] for r in train})
    means = torch.stack([e_train[[i for i, r in enumerate(train) if r["category"] == c]].mean(0) for c in categories])
    means = torch.nn.functional.normalize(means, dim=1)    # [C, H]

    def right(e: torch.Tensor, records: list[dict]) -> list[bool]:
        guess = (e @ means.T).argmax(1).tolist()
        return [categories[g] == r["category"] for g, r in zip(guess, records)]

    def share(flags: list[bool]) -> str:
        return f"{100 * sum(flags) / max(1, len(flags)):.1f} % of {len(flags)}"

    on_test, on_hand = right(e_test, test), right(e_hand, handwritten)
    print("category by nearest training-question mean (frozen backbone, mean pooling)")
    print("  held-out products, templates seen:    ", share([f for f, r in zip(on_test, test) if r["template_seen"]]))
    print("  held-out products, templates held out:", share([f for f, r in zip(on_test, test)
                                                            if not r["template_seen"]]))
    print("  hand-written:                         ", share(on_hand))
    predictions = read(paths.prediction_file("test"))
    single = [(f, p["prediction"] == r["output"]) for f, p, r in zip(on_test, predictions, test)
              if r["kind"] == "single"]
    misses = [f for f, model_right in single if not model_right]
    hits = [f for f, model_right in single if model_right]
    print(f"  the model's single-hop misses it gets right: {sum(misses)} of {len(misses)}")
    print(f"  the model's single-hop hits it gets wrong:   {len(hits) - sum(hits)} of {len(hits)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
