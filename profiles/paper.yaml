# The paper's scale (AssemMate, Zheng et al.): apply with `dvc exp run $(assemmate profile paper)`.
# Flat "section.key: value" overrides of params.yaml; keys not named keep their defaults.
split.subgraphs: 148
qa.train_pairs: 22000
qa.random_questions_per_graph: null
