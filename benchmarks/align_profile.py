"""Benchmark: where an align training step spends its time, on this machine.

Builds the default-profile model (untrained) and times the parts of N training batches of
data/qa/train.json: collation, graph tokens (GCN + projectors), prompt assembly, the frozen
backbone's forward pass, the decoder head (pointer or program), the loss, the backward pass and
the optimiser step.

    .venv/bin/python benchmarks/align_profile.py [-n 20] [--threads 2] [--decoder pointer|program]
"""

from __future__ import annotations

import argparse
import random
import time

import torch
from torch.nn.utils.rnn import pad_sequence

from pipeline.alignment.checkpoint import build_qa_model
from pipeline.alignment.flows import graphs_by_id, read_records
from pipeline.alignment.loss import alignment_loss
from pipeline.alignment.model import Encoded
from pipeline.alignment.training import length_bucketed_batches
from pipeline.encoders.store import load_vectors
from pipeline.encoders.vocabulary import Dictionary
from pipeline.params import load_params


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-n", type=int, default=20, help="batches to time")
    parser.add_argument("--threads", type=int, default=torch.get_num_threads())
    parser.add_argument("--decoder", choices=("pointer", "program"), help="default: align.decoder")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    params = load_params()
    p, paths = params.align, params.paths
    if args.decoder:
        p = p.model_copy(update={"decoder": args.decoder})
    dictionary = Dictionary.load(f"{paths.semantic}/dictionary.json")
    _, semantic, _ = load_vectors(f"{paths.semantic}/vectors.safetensors")
    graphs = graphs_by_id(paths.graph_dirs)
    torch.manual_seed(0)
    model, inputs = build_qa_model(p, dictionary, semantic, paths.graph_encoder)
    examples = [inputs.example(graphs[r["graph_id"]], r["input"], r["answer_entities"], r["category"], r["anchor"])
                for r in read_records(paths.qa_file("train"))[:2000]]
    examples = [e for e in examples if e.trainable(p.decoder)]
    batches = length_bucketed_batches(examples, p.batch_size, random.Random(0))[:args.n]
    optimizer = torch.optim.AdamW([q for q in model.parameters() if q.requires_grad], lr=p.lr)
    parts = dict.fromkeys(["collate", "graph tokens", "prompt", "backbone", "decoder", "loss", "backward", "step"], 0.0)
    model.train()
    for indices in batches:
        marks = [time.perf_counter()]
        batch = inputs.collate([examples[j] for j in indices], graphs, p.decoder)
        marks.append(time.perf_counter())
        graph = list(model.graph_token_embeddings(batch).split(batch.token_counts))
        marks.append(time.perf_counter())
        sequences, prompt_end = model.prompt_sequences(batch, False, graph)
        lengths = torch.tensor([s.shape[0] for s in sequences])
        embeds = pad_sequence(sequences, batch_first=True)                              # [B, L, H]
        mask = (torch.arange(embeds.shape[1])[None] < lengths[:, None]).long()
        marks.append(time.perf_counter())
        out = model.backbone(embeds, mask)
        marks.append(time.perf_counter())
        keys, allowed, query = model.pointer_inputs(batch, Encoded(embeds, out.hidden, out.logits, prompt_end, graph))
        if model.pointer is not None:
            logits, targets = model.pointer(keys, allowed, query, batch.pointer_targets), batch.pointer_targets
        else:
            logits, targets = model.program(keys, allowed, query), batch.program_targets
        marks.append(time.perf_counter())
        loss = alignment_loss(logits, targets, p.penalty_lambda, p.penalty_k, p.penalty_max_ratio)
        marks.append(time.perf_counter())
        optimizer.zero_grad(set_to_none=True)
        loss.total.backward()
        marks.append(time.perf_counter())
        optimizer.step()
        marks.append(time.perf_counter())
        for name, start, end in zip(parts, marks, marks[1:]):
            parts[name] += end - start
    total = sum(parts.values())
    print(f"{p.decoder} decoder, {len(batches)} batches of {p.batch_size}, {args.threads} thread(s): "
          f"{total / len(batches):.3f} s a batch")
    print(", ".join(f"{name} {100 * t / total:.0f} %" for name, t in parts.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
