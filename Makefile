# make run   - set up the virtual environment (if needed) and run the main job on the default data (synthetic)
# make test  - set up the virtual environment (if needed) and run the tests (all, slow ones included)
# make test-fast - the tests without the slow end-to-end runs

PYTHON ?= python3.11
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-$(shell cksum pyproject.toml | cut -d' ' -f1)
OUT ?= outputs
# pytest-xdist processes for make test / test-fast (0: all tests in this process, in file order)
TEST_WORKERS ?= 2

.PHONY: setup browser run run-gre3d3 perception-hard interact tables tables-stars2 tables-synthetic bench test test-fast lint clean

$(STAMP): pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "need $(PYTHON) (Python 3.11: the CPU torch wheel is for 3.11)"; exit 1; }
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,cluster,bench]'
	rm -f $(VENV)/.installed-*
	touch $(STAMP)

setup: $(STAMP)

# The main job on the default data, the synthetic RGB-D corpus (generated into .cache/ on first use)
run: setup
	$(PY) evaluate.py task=perception report_path=$(OUT)/perception.json
	$(PY) evaluate.py task=oracle report_path=$(OUT)/oracle.json
	$(PY) train.py run_dir=$(OUT)/train/lsp_det trainer.progress=false
	$(PY) generate.py run_dir=$(OUT)/train/lsp_det scene=1 target=o1

# The same on GRE3D3 (read from ../shared)
run-gre3d3: setup
	$(PY) evaluate.py task=perception data=gre3d3 report_path=$(OUT)/gre3d3/perception.json
	$(PY) evaluate.py task=oracle data=gre3d3 report_path=$(OUT)/gre3d3/oracle.json
	$(PY) train.py data=gre3d3 run_dir=$(OUT)/gre3d3/train/lsp_det trainer.progress=false
	$(PY) generate.py run_dir=$(OUT)/gre3d3/train/lsp_det scene=1 target=o1

# RGB segmentation on the synthetic hard cases, RGB only (80 scenes each; a report per case in $(OUT)/hard/).
# HARD_SEED=1 draws the scenes of generator seed 1, on which the settings fitted on seed 0 are tested
HARD_SEED ?= 0
perception-hard: setup
	for case in synthetic_rgb synthetic_rgb_stacks synthetic_rgb_grey synthetic_rgb_occluded synthetic_rgb_gre3d synthetic_rgb_stars2; do \
	  $(PY) evaluate.py task=perception data=$$case data.generator.scenes=80 data.generator.seed=$(HARD_SEED) \
	    report_path=$(OUT)/hard/$${case}$(if $(filter-out 0,$(HARD_SEED)),_seed$(HARD_SEED)).json || exit 1; \
	done
	$(PY) -m lsp_torch.synthetic.occluded --corpus ../shared/data/stars2 --out .cache/stars2_occluded
	$(PY) evaluate.py task=perception data=stars2 data.root=.cache/stars2_occluded report_path=$(OUT)/hard/stars2_occluded.json

# The interactive page on http://127.0.0.1:8000 (from an empty model; RUN=outputs/train/lsp_det to start trained)
interact: setup
	$(PY) interact.py $(if $(RUN),run_dir=$(RUN))

# Tables I, II and III, no_language and all-objects on GRE3D3 over seeds 0-2 (trains the four variants per seed
# on first use: about 45 minutes on 2 cores); tables-stars2 and tables-synthetic the same for the other corpora
tables: setup
	$(PY) evaluate.py task=denotation data=gre3d3 'seeds=[0,1,2]' run_dir=$(OUT)/gre3d3 report_path=$(OUT)/gre3d3/denotation_seeds.json
	$(PY) evaluate.py task=generation data=gre3d3 'seeds=[0,1,2]' run_dir=$(OUT)/gre3d3 report_path=$(OUT)/gre3d3/generation_seeds.json

tables-stars2: setup
	$(PY) evaluate.py task=oracle data=stars2 report_path=$(OUT)/stars2/oracle.json
	$(PY) evaluate.py task=denotation data=stars2 'seeds=[0,1,2]' run_dir=$(OUT)/stars2 report_path=$(OUT)/stars2/denotation_seeds.json
	$(PY) evaluate.py task=generation data=stars2 'seeds=[0,1,2]' run_dir=$(OUT)/stars2 report_path=$(OUT)/stars2/generation_seeds.json

tables-synthetic: setup
	$(PY) evaluate.py task=denotation 'seeds=[0,1,2]' run_dir=$(OUT)/synthetic report_path=$(OUT)/synthetic/denotation_seeds.json
	$(PY) evaluate.py task=generation 'seeds=[0,1,2]' run_dir=$(OUT)/synthetic report_path=$(OUT)/synthetic/generation_seeds.json

bench: setup
	$(PY) benchmarks/synthetic.py --out $(OUT)/bench_synthetic.json
	$(PY) benchmarks/perception.py --out $(OUT)/bench_perception.json --baseline d81e2c1
	$(PY) benchmarks/interactive.py --out $(OUT)/bench_interactive.json
	$(PY) benchmarks/inference.py --out $(OUT)/bench_inference.json
	$(PY) benchmarks/train_cv.py --out $(OUT)/bench_train_cv.json --baseline 079aee6
	$(PY) benchmarks/scaling.py --out $(OUT)/bench_scaling.json --plot $(OUT)/scaling.png
	$(PY) benchmarks/memory.py --out $(OUT)/bench_memory.json
	$(PY) benchmarks/generation.py --run-dir $(OUT)/denotation/lsp_det --out $(OUT)/bench_generation.json

# Debian's Chromium and ChromeDriver for the browser tests, espeak-ng for spoken descriptions (installed as root
# with apt-get when missing; elsewhere install them yourself)
browser:
	@if [ ! -x /usr/bin/chromium ] || [ ! -x /usr/bin/chromedriver ] || ! command -v espeak-ng >/dev/null 2>&1; then \
	  if command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
	    apt-get install -y --no-install-recommends chromium chromium-driver espeak-ng >/dev/null 2>&1 || \
	    { apt-get update >/dev/null && apt-get install -y --no-install-recommends chromium chromium-driver espeak-ng >/dev/null; }; \
	  else echo "browser tests need /usr/bin/chromium and /usr/bin/chromedriver (Debian: chromium chromium-driver)"; fi; \
	fi

test: setup browser lint
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile

test-fast: setup
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile -m "not slow"

lint: setup
	$(PY) -m ruff check lsp_torch tests benchmarks notebooks train.py evaluate.py generate.py ground.py interact.py

clean:
	rm -rf $(VENV) .cache outputs
