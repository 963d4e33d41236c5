# mocapgeo: `make demo` sets up and runs the main job on the samples, `make test` runs the tests.
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
SAMPLES = data/samples
OUT    ?= build/demo

.PHONY: venv demo test coverage lint bench paper docs docs-check clean

$(BIN)/mocapgeo: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev,plot,distributed]'
	touch $@

venv: $(BIN)/mocapgeo

demo: venv
	mkdir -p $(OUT)
	$(BIN)/mocapgeo info $(SAMPLES)/16_15.amc $(SAMPLES)/16_35.amc
	$(BIN)/mocapgeo convert $(SAMPLES)/16_15.amc -o $(OUT)/16_15.bvh
	$(BIN)/mocapgeo loopify $(SAMPLES)/16_35.amc -o $(OUT)/16_35_loop.bvh --report $(OUT)/16_35_seam.json
	$(BIN)/mocapgeo blend $(SAMPLES)/16_15.amc $(SAMPLES)/16_35.amc -s 0.5 -o $(OUT)/walk_run_0.50.bvh
	$(BIN)/mocapgeo distance $(SAMPLES)/*.amc --metric shape -o - | $(BIN)/mocapgeo cluster - -k 2

test: venv
	$(BIN)/pytest -q -rs -p no:cacheprovider tests

# the coverage of manifold/ with the numba kernels run as Python, so that their lines count
coverage: venv
	NUMBA_DISABLE_JIT=1 $(BIN)/pytest -q -p no:cacheprovider --cov=mocapgeo.manifold \
	  --cov-report=term tests/test_kernels.py tests/test_sphere.py tests/test_curves.py

# the examples of the README and docs/, run on data/samples: refresh their outputs in place, or check them
docs: venv
	$(BIN)/python tests/doc_blocks.py --write

docs-check: venv
	$(BIN)/python tests/doc_blocks.py

lint: venv
	$(BIN)/ruff check mocapgeo tests bench studies

bench: venv
	$(BIN)/pip install --quiet -e '.[bench]'
	for b in bench/*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

paper: venv
	$(BIN)/python bench/subject16.py

clean:
	rm -rf build .pytest_cache
