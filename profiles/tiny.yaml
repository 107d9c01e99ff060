# A smoke-test scale: the whole default pipeline (every stage of dvc.yaml, through `report`)
# in a few minutes on 2 CPU cores. Apply with `dvc exp run $(assemmate profile tiny)`; the e2e
# tests (tests/test_pipeline_e2e.py) run it this way. The figures it gives mean nothing: a
# few products' subgraphs and QA pairs, one short epoch of every model, a handful of scenes,
# one grasp case a kind. Flat "section.key: value" overrides of params.yaml; keys not named
# keep their defaults.
split.subgraphs: 8
split.random_graphs_per_level: 2
qa.train_pairs: 200
# 40 questions a held-out product: enough for a multi-hop grasp case in the one test scene
qa.test_questions_per_graph: 40
qa.random_questions_per_graph: 8
# batched, short names: not bitwise reproducible name by name, but ~10x faster
text_encoder.batch_size: 64
text_encoder.max_length: 16
graph_encoder.epochs: 2
graph_encoder.compare: [none]
align.train_pairs: 32
align.epochs: 1
# the comparison: every baseline and ablation (comparison.ablations as in params.yaml) on a
# few pairs, one epoch, scored on a few questions with short retrieved texts
comparison.train_pairs: 24
comparison.epochs: 1
comparison.test_questions: 8
comparison.random_questions: 8
comparison.retrieval_tokens: 128
comparison.baselines: [text_triple, text_triple_lora, document, document_lora]
# the zero-shot row on the packaged SmolLM2 (~30 s to load) answers three questions
comparison.zero_shot.test_questions: 2
comparison.zero_shot.random_questions: 1
comparison.zero_shot.max_answer_tokens: 8
# half of the 240 held-out questions timed at batch 1 (evenly spread), so the comparison's
# 8-question sample holds timed ones for its latency plot
scoring.timed_questions: 120
# 7 scenes of one view: 4 of the robot's product (2 train, 1 val, 1 test) and 3 of a product
# the detector never trains on (split unseen); small images, quick settling
scenes.products: [HTRV16M_B0A, CR06A]
scenes.unseen_products: [CR06A]
scenes.scenes: 7
scenes.views_per_scene: 1
scenes.classifier_scenes: 2      # of the robot's product: split classifier
scenes.objects_per_scene: 12
scenes.image_width: 320
scenes.image_height: 240
scenes.settle_s: 1.0
scenes.settle_max_s: 2.0
scenes.val_fraction: 0.25
scenes.test_fraction: 0.25
scenes.scenes_per_task: 2
scenes.enhanced_examples: 1
detector.epochs: 1
detector.imgsz: 64
detector.batch: 4
detector.workers: 0
detector.classifier.crop_px: 16
detector.classifier.width: 4
detector.classifier.epochs: 1
detector.classifier.batch: 4
# one single- and one multi-hop case, one run each; the tiny QA model rarely names an object
# of the one test scene, so the reference answers drive the robot
grasp.cases.single: 1
grasp.cases.multi: 1
grasp.cases.runs: 1
grasp.cases.answers: gold
grasp.max_grasps_per_target: 2
grasp.isolated_poses: 1
grasp.clutter_picks: 1
grasp.frame_strips: 1
