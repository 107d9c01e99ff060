#!/usr/bin/env bash
# Benchmark: add a product, then retrain from scratch and from the promoted base
# (docs/add-a-product.md, step 4). ~20 minutes on 2 cores.
#
#   bash benchmarks/incremental_retrain.sh [WORKDIR]
#
# Run it in a checkout whose default-profile outputs are in DVC's cache (after `make repro`
# or `dvc pull`; `dvc status` clean). It clones the checkout into WORKDIR (default: a new
# temporary directory), sharing this checkout's .venv and DVC cache, and there:
#   1. promotes the trained model (`assemmate promote`);
#   2. adds docs/examples/CVK08S.md as a training product;
#   3. `dvc repro evaluate` from scratch (align.init: scratch), timed;
#   4. `dvc repro evaluate` from the base (align.init: base, the promoted md5), timed;
#   5. scores the base, the scratch model and the fine-tuned one with benchmarks/new_product.py.
# Outputs in WORKDIR/out: each run's qa_metrics.json and align.json, new_product.json.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d /tmp/incremental.XXXXXX)}
export DVC_NO_ANALYTICS=1
rm -rf "$work/repo" "$work/out" && mkdir -p "$work/out"
out=$work/out
git clone -q "$repo" "$work/repo" && cd "$work/repo"
ln -s "$repo/.venv" .venv
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$PWD
dvc cache dir --local "$repo/.dvc/cache"
dvc checkout -q
dvc status | tail -1
assemmate promote | tee "$out/promote.txt"
md5=$(grep -o 'align.base.md5: [0-9a-f]*' "$out/promote.txt" | cut -d' ' -f2)
cp docs/examples/CVK08S.md data/documents/
run() {   # NAME: dvc repro evaluate, timed; its model and figures kept under $out
  local start=$(date +%s)
  bash scripts/with_prefect_server.sh dvc repro evaluate > "$out/$1.log" 2>&1
  echo "$1: dvc repro evaluate $(( $(date +%s) - start )) s" | tee -a "$out/times.txt"
  cp -r models/qa "$out/$1_qa"
  cp reports/qa_metrics.json "$out/$1_qa_metrics.json"
  cp reports/align.json "$out/$1_align.json"
}
run scratch
python - "$md5" <<'PY'
import sys
from pathlib import Path
params = Path("params.yaml")
text = params.read_text()
for old, new in (("  init: scratch ", "  init: base    "), ("    md5: null ", f"    md5: {sys.argv[1]} ")):
    if old not in text:
        sys.exit(f"params.yaml: no {old.strip()!r} to set (align.init / align.base.md5)")
    text = text.replace(old, new, 1)      # the first ones are align's (detector's come later)
params.write_text(text)
PY
run base
python benchmarks/new_product.py --product CVK08S --model before=models/base/qa --model "scratch=$out/scratch_qa" \
  --model "base=$out/base_qa" > "$out/new_product.json"
cat "$out/times.txt" "$out/new_product.json"
