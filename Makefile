# The two entry points of the README. Both set up everything they need first.
export DVC_NO_ANALYTICS := 1
export PATH := $(CURDIR)/.venv/bin:$(PATH)
VENV := .venv/bin
PYTEST := $(VENV)/python -m pytest -q

.PHONY: setup help repro restore test test-fast test-sim test-e2e lint bench

setup:  ## system packages, .venv and pip packages (idempotent; the targets below but help run it first)
	bash scripts/setup.sh

help:  ## list the targets
	@grep -E '^[a-zA-Z0-9_-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/^([a-zA-Z0-9_-]+):.*## /\1\t/' | expand -t 12

repro: setup  ## run the whole pipeline, default profile (one Prefect server for every stage)
	bash scripts/with_prefect_server.sh $(VENV)/dvc repro

restore: setup  ## after an interrupted stage: the last committed outputs back (git-tracked metrics, then DVC's cache)
	git checkout HEAD -- dvc.lock $$(git ls-files reports)
	$(VENV)/dvc checkout --force

# two pytest-xdist workers, one torch thread each: the e2e stages are mostly single-threaded
# imports, so the tiny-profile scenario (its own xdist group) runs beside the other tiers;
# two threads a process on two busy cores would spin at every parallel region
test: setup  ## the whole test suite, all three tiers: unit, sim and e2e (what CI runs; two workers)
	OMP_NUM_THREADS=1 $(PYTEST) -n 2 --dist loadgroup

# one torch thread: the unit tier's tensors are tiny, and two threads on two busy cores spin
# (a test can take 20x longer while other work runs on the machine)
test-fast: setup  ## the unit tier only (no sim, no e2e; under 3 minutes on 2 cores)
	OMP_NUM_THREADS=1 $(PYTEST) -m "not sim and not e2e"

test-sim: setup  ## the sim tier: SAPIEN, ManiSkill/mplib, YOLO, gloo/torchrun, Dask, CLI subprocesses
	$(PYTEST) -m sim

test-e2e: setup  ## the e2e tier: scenarios in fresh clones, the whole pipeline at profiles/tiny.yaml (~8-10 min)
	$(PYTEST) -m e2e

lint: setup  ## ruff check (pyproject.toml [tool.ruff])
	$(VENV)/ruff check .

bench: setup  ## stage timings: data stages at paper scale (< 60 s), encoder stages default (< 300 s); QA latency (< 0.05 s); anchors linked (hand-written >= 92 %); the keyword-rule baseline beside the model; scene synthesis (>= 2 images/s); grasp episode speed; the backbone's matrix product in GFLOP/s
	$(VENV)/python benchmarks/stage_times.py --profile paper --stages ingest split qa
	$(VENV)/python benchmarks/stage_times.py --profile none --stages text_encoder graph_encoder
	$(VENV)/python benchmarks/qa_latency.py
	$(VENV)/python benchmarks/linking_coverage.py --show 0
	$(VENV)/python benchmarks/keyword_rule.py
	$(VENV)/python benchmarks/scoring_throughput.py
	$(VENV)/python benchmarks/scene_throughput.py
	$(VENV)/python benchmarks/grasp_episodes.py
	$(VENV)/python benchmarks/backbone_matmul.py
