# Two commands: `make demo` (the main study) and `make test` (the suite, slow end-to-end checks
# apart); `make test-all` adds the tests marked slow.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-all bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,bench]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/python experiments/01_truck_on_grade.py --out out

PYTEST := $(BIN)/python -m pytest -n 2 --dist loadfile -q --durations=15

test: $(STAMP)
	$(PYTEST) -m "not slow"

test-all: $(STAMP)
	$(PYTEST)

bench: $(STAMP)
	$(BIN)/python benchmarks/b1_planar_truck_sweep.py --out benchmarks/out
	$(BIN)/python benchmarks/b2_degrees_of_freedom.py --out benchmarks/out
	$(BIN)/python benchmarks/b3_batch_scaling.py --out benchmarks/out
	$(BIN)/python benchmarks/b3_batch_scaling.py --batch-steps shared --chunk 1024 \
		--batches 1,16,256,1024,4096,16384,65536,100000 --out benchmarks/out
	$(BIN)/python benchmarks/b1_sweep_gradient.py --out benchmarks/out

clean:
	rm -rf $(VENV) out
