"""Graph-based QA: grounding questions in the graph, projectors into a frozen language model,
answer decoders, training and inference (issue: alignment)."""
