# Two commands for a fresh machine: `make demo` (the main job) and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# The real ROS 2 command line (ros2 run/launch/topic/param) for the tests, where this machine
# has it; without it the tests that need it skip and say why
ROS2_CLI ?= $(firstword $(wildcard ../shared/ros2-cli /work/shared/ros2-cli))
ROS2_STAMP := $(VENV)/.ros2-cli
# tf2_msgs (no wheel) built into the venv with the ros2-cli's colcon, for the simulator's /tf
IFACE_STAMP := $(VENV)/.interfaces
DEMO_OUT ?= runs/demo

.PHONY: venv demo test lint test-unit test-integration bench bench-check models seeds clean

venv: $(STAMP)

$(STAMP): setup.py constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --upgrade pip
	$(BIN)/pip install -c constraints.txt -e '.[ros,train,test,sweep]'
	touch $(STAMP)

demo: venv $(IFACE_STAMP)
	rm -rf $(DEMO_OUT)
	$(BIN)/formation-control demo --followers 4 --steps 1000 --seed 0 --out $(DEMO_OUT)

$(ROS2_STAMP): $(STAMP)
	@if [ -n "$(ROS2_CLI)" ]; then bash $(ROS2_CLI)/install.sh $(VENV) && touch $@; \
	else echo "no ros2-cli here (../shared/ros2-cli): the ros2 run/launch tests will skip"; fi

$(IFACE_STAMP): $(ROS2_STAMP) interfaces/install.sh $(wildcard interfaces/*/* interfaces/*/msg/*)
	@if [ -x $(BIN)/colcon ]; then bash interfaces/install.sh $(VENV) && touch $@; \
	else echo "no colcon (ros2-cli) here: tf2_msgs not built, the simulator broadcasts no TF"; fi

test: lint test-unit test-integration

lint: venv
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

test-unit: venv
	$(BIN)/pytest -q test/unit

test-integration: venv $(ROS2_STAMP) $(IFACE_STAMP)
	$(BIN)/pytest -q test/integration

bench: venv
	$(BIN)/python bench/bench_world.py
	$(BIN)/python bench/bench_avoidance.py
	$(BIN)/python bench/bench_train.py
	$(BIN)/python bench/bench_nodes.py

# Fails when the world is slower than the floors in bench/floors.json (a timing: not in `make test`)
bench-check: venv
	$(BIN)/python bench/bench_check.py

COSTS := stream apf-risk apf-stop exponential

# Retrain the four shipped policies, seed 0, two at a time on the 2 cores (13-20 min each;
# the command of each is in models/<cost>/config.json)
models: venv
	printf '%s\n' $(COSTS) | xargs -P 2 -I{} $(BIN)/formation-control train --cost {} --seed 0 --out models/{} --overwrite

# Seeds 1 and 2 of every cost, for the comparison of costs (docs/RESULTS.md); checkpoints are not kept
seeds: venv
	for seed in 1 2; do for cost in $(COSTS); do echo $$cost $$seed; done; done | \
		xargs -P 2 -L 1 sh -c '$(BIN)/formation-control train --cost $$0 --seed $$1 --out models/seeds/$$0-seed$$1 --overwrite && rm models/seeds/$$0-seed$$1/checkpoint.pt'

clean:
	rm -rf $(VENV) build install log runs *.egg-info
