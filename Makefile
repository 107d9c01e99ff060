# The two entry points of the README. Both set up everything they need first.
export DVC_NO_ANALYTICS := 1
export PATH := $(CURDIR)/.venv/bin:$(PATH)
VENV := .venv/bin

.PHONY: setup repro test test-fast bench

setup:
	bash scripts/setup.sh

repro: setup  ## run the whole pipeline, default profile
	$(VENV)/dvc repro

test: setup   ## the whole test suite, slow end-to-end tests included (what CI runs)
	$(VENV)/python -m pytest -q

test-fast: setup  ## skip the slow end-to-end tests
	$(VENV)/python -m pytest -q -m "not slow"

bench: setup  ## stage timings: data stages at paper scale (< 60 s), encoder stages default (< 300 s); QA latency (< 0.05 s); scene synthesis (>= 2 images/s); grasp episode speed
	$(VENV)/python benchmarks/stage_times.py --profile paper --stages ingest split qa
	$(VENV)/python benchmarks/stage_times.py --profile none --stages text_encoder graph_encoder
	$(VENV)/python benchmarks/qa_latency.py
	$(VENV)/python benchmarks/scene_throughput.py
	$(VENV)/python benchmarks/grasp_episodes.py
