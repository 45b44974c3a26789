# reward-sweeper: `make demo` runs a small real sweep, `make test` runs the tests.
PYTHON ?= python3
VENV ?= .venv
TORCH_SPEC ?= torch==2.13.0
PIP_TORCH_ARGS ?=
MYO_SIM_SPEC ?= myo-sim==0.2.4
BIN := $(VENV)/bin
# Debian packages: offscreen MuJoCo rendering (EGL on Mesa); for the tests also Chromium (the
# report page), shellcheck (SLURM template) and docker-compose (compose file validation)
SYSTEM_PACKAGES ?= libegl1 libegl-mesa0 libgl1-mesa-dri chromium shellcheck docker-compose

.PHONY: venv system-deps test test-fast demo bench lint clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

# the CPU build of torch first, so that stable-baselines3 does not pull a CUDA build
$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/pip install -q $(PIP_TORCH_ARGS) "$(TORCH_SPEC)"
	$(BIN)/pip install -q -e ".[test]"
	# model mobl26: myo-sim pins mujoco<4 but runs on mujoco 4, so it is installed without deps
	$(BIN)/pip install -q --no-deps "$(MYO_SIM_SPEC)"
	touch $@

venv: $(VENV)/.installed

system-deps:
	@missing=$$(for p in $(SYSTEM_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done); \
	if [ -z "$$missing" ]; then echo "system packages present"; \
	elif [ "$$(id -u)" != 0 ]; then echo "as root: apt-get install" $$missing; exit 1; \
	else export DEBIAN_FRONTEND=noninteractive; \
	  apt-get install -y -q --no-install-recommends $$missing \
	  || { apt-get update -q && apt-get install -y -q --no-install-recommends $$missing; }; fi

# all tests: those that start no Ray and train nothing on both cores, then the rest one by one
# everything on both cores, except the slow tests that kill processes or wait for states of
# concurrent work: those run one at a time, after the others
test: venv
	$(BIN)/python -m pytest -q -m "not serial" -n 2 --dist loadfile --durations=15
	$(BIN)/python -m pytest -q -m serial --durations=15

# everything that starts no Ray and trains nothing, on both cores
test-fast: venv
	$(BIN)/python -m pytest -q -m "not slow" -n 2

demo: venv
	$(BIN)/sweeper submit studies/pointing_quick.yaml --storage sqlite:///demo.db
	$(BIN)/sweeper results pointing_quick --by-config --storage sqlite:///demo.db

bench: venv
	$(BIN)/python benchmarks/env_throughput.py

lint: venv
	$(BIN)/ruff check envs sweeper tests benchmarks
	$(BIN)/ruff format --check envs sweeper tests benchmarks

clean:
	rm -rf $(VENV) demo.db runs
