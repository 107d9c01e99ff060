"""Graph encoders: the semantic name encoder (BERT family) and the CompGCN structural encoder,
plus the graph-token builder that turns both into per-graph token matrices."""
