# Two commands for a fresh machine: `make demo` (the main job) and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_OUT ?= runs/demo

.PHONY: venv demo test test-unit test-integration bench models clean

venv: $(STAMP)

$(STAMP): setup.py
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --upgrade pip
	$(BIN)/pip install -e '.[ros,train,test]'
	touch $(STAMP)

demo: venv
	rm -rf $(DEMO_OUT)
	$(BIN)/formation-control demo --followers 4 --steps 1000 --seed 0 --out $(DEMO_OUT)

test: test-unit test-integration

test-unit: venv
	$(BIN)/pytest -q test/unit

test-integration: venv
	$(BIN)/pytest -q test/integration

bench: venv
	$(BIN)/python bench/bench_world.py
	$(BIN)/python bench/bench_avoidance.py
	$(BIN)/python bench/bench_train.py
	$(BIN)/python bench/bench_nodes.py

# Retrain the four shipped policies (about 20 min each on 2 cores; the commands are in models/*/config.json)
models: venv
	for cost in stream apf-risk apf-stop exponential; do \
		$(BIN)/formation-control train --cost $$cost --seed 0 --out models/$$cost --overwrite || exit 1; \
	done

clean:
	rm -rf $(VENV) build install log runs *.egg-info
