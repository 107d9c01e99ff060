"""Benchmark: how close the backbone's matrix products run to this CPU's limit.

Times ``torch.nn.functional.linear`` on the shape of a MiniLM feed-forward layer over one
evaluate batch (32 questions x 125 tokens ~ 4000 rows, [4000, 384] x [384, 1536]) in fp32,
and the same product through torch's dynamic int8 quantisation, and prints GFLOP/s of each.
Linear layers are ~70 % of an evaluate batch and, with the backward pass, ~86 % of an align
step (cProfile), so these figures bound what any rewrite of those stages can gain on the CPU.

    .venv/bin/python benchmarks/backbone_matmul.py
"""

from __future__ import annotations

import time
import warnings

import torch

ROWS, IN, OUT = 4000, 384, 1536


def gflops(fn, rounds: int = 7, repeats: int = 10) -> float:
    """The best round's rate (the machine's speed wanders; the best round is its capability)."""
    for _ in range(3):
        fn()                                        # warm-up (allocations, kernel choice, clocks)
    best = float("inf")
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(repeats):
            fn()
        best = min(best, (time.perf_counter() - start) / repeats)
    return 2 * ROWS * IN * OUT / best / 1e9


def main() -> int:
    torch.manual_seed(0)
    x = torch.randn(ROWS, IN)
    layer = torch.nn.Linear(IN, OUT)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")              # torch.ao's deprecation notice
        int8 = torch.ao.quantization.quantize_dynamic(torch.nn.Sequential(layer), {torch.nn.Linear},
                                                      dtype=torch.qint8)
    with torch.inference_mode():
        fp32_rate = gflops(lambda: layer(x))
        int8_rate = gflops(lambda: int8(x))
    print(f"linear [{ROWS}, {IN}] x [{IN}, {OUT}], {torch.get_num_threads()} threads: "
          f"fp32 {fp32_rate:.1f} GFLOP/s, dynamic int8 {int8_rate:.1f} GFLOP/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
