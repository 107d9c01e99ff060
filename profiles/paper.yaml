# The paper's scale (AssemMate, Zheng et al.): apply with `dvc exp run $(assemmate profile paper)`.
# Flat "section.key: value" overrides of params.yaml; keys not named keep their defaults.
# On a GPU machine add `-S text_encoder.device=cuda -S graph_encoder.device=cuda`; for the
# paper's BERT add `-S text_encoder.model_path=/path/to/local/bert-base-uncased`.
split.subgraphs: 148
qa.train_pairs: 22000
qa.random_questions_per_graph: null
graph_encoder.embed_dim: 768
graph_encoder.epochs: 60
graph_encoder.compare: [mult, none]
# Graph QA on the paper's backbone: a local LLaMA-3-8B (4-bit, CUDA) decoding free text.
# Put the weights (a Hugging Face directory with config.json) at models/llama-3-8b or name
# another local path; nothing is downloaded. Add -S align.mode=paper for the paper's
# question-agnostic graph tokens.
align.backbone.model_path: models/llama-3-8b
align.backbone.kind: causal
align.backbone.load_in_4bit: true
align.decoder: generate
align.projector_activation: softmax
align.device: cuda
align.batch_size: 4
align.lr: 0.0001
align.epochs: 3
# The comparison on the paper's scale: every question, the whole text where LLaMA-3's 8k
# window holds it, LoRA on LLaMA's attention projections.
comparison.train_pairs: 22000
comparison.epochs: 3
comparison.test_questions: null
comparison.random_questions: null
comparison.retrieval_tokens: 8192
comparison.baselines: [text_triple, text_triple_lora, document, document_lora]
comparison.lora.target_modules: [q_proj, v_proj]
# Stacked scenes and the detector at the paper's scale: 2,000 images (500 scenes x 4 views)
# of every product, YOLO11-seg at 640 for 100 epochs on the GPU.
scenes.products: null
scenes.scenes: 500
scenes.classifier_scenes: 2000   # the part classifier's own scenes (not timed at this scale)
scenes.workers: 8
scenes.shadows: true
detector.imgsz: 640
detector.epochs: 100
detector.batch: 32
detector.workers: 8
detector.close_mosaic: 10
detector.device: cuda
# The grasp evaluation at the paper's scale: 10 planning cases x 10 runs each, kind by kind.
grasp.cases.single: 10
grasp.cases.multi: 10
grasp.cases.runs: 10
grasp.workers: 8
grasp.clutter_picks: null    # every free object of the test scenes picked once
grasp.isolated_poses: 3      # every class alone in up to three of its rest poses
