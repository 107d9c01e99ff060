# The paper's scale (AssemMate, Zheng et al.): apply with `dvc exp run $(assemmate profile paper)`.
# Flat "section.key: value" overrides of params.yaml; keys not named keep their defaults.
# On a GPU machine add `-S text_encoder.device=cuda -S graph_encoder.device=cuda`; for the
# paper's BERT add `-S text_encoder.model_path=/path/to/local/bert-base-uncased`.
split.subgraphs: 148
qa.train_pairs: 22000
qa.random_questions_per_graph: null
graph_encoder.embed_dim: 768
graph_encoder.epochs: 60
