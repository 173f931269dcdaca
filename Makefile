# fspgen — the README's two commands: `make demo` and `make test`.
# Both set up everything they need: Debian toolchains, .venv, torch (CPU) first, then the project.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip
APT_PACKAGES := gcc make cmake gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm gcc-avr avr-libc binutils-avr simavr arduino-builder arduino-core-avr
DEMO_DIR ?= runs/demo
DEMO_LEGS ?= 4
DEMO_MINUTES ?= 3
# The demo's 1.5-minute polish with session 8's settings: the stricter default polish (steady objective, a fall
# costing 200 m, 56 confirmation episodes) needs more than 1.5 minutes to leave the 3 m shuffle the search
# leaves at 4 legs seed 0 (3.3 m against 21.2 m, session 10); see the README's Results.
DEMO_POLISH ?= --fit-objective walk --fall-cost 50 --polish-confirm-episodes 24
# pytest-xdist workers; loadscope keeps a module's tests (and its module fixtures) on one worker.
# One torch thread each: two workers with two intra-op threads apiece thrash two cores (TD3 tests 7x slower).
TEST_JOBS ?= 2

.PHONY: setup apt test demo bench clean

setup: $(VENV)/.installed

# Debian packages: the cross compilers and emulators the export tests run on.
apt:
	@missing=""; for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	fi

$(VENV)/.installed: pyproject.toml
	@$(PYTHON) -m venv $(VENV) 2>/dev/null || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null && $(PYTHON) -m venv $(VENV); }
	$(PIP) install -q --upgrade pip
	# torch first and pinned: a bare requirement would pull a multi-GB CUDA build.
	$(PIP) install -q torch==2.13.0
	$(PIP) install -q -e ".[test]"
	touch $@

test: apt setup
	OMP_NUM_THREADS=1 $(PY) -m pytest -n $(TEST_JOBS) --dist loadscope

demo: apt setup
	rm -rf $(DEMO_DIR)
	$(VENV)/bin/fspgen env --legs 8 --render $(DEMO_DIR)/walker8.gif --steps 200
	$(VENV)/bin/fspgen train --method fsp-dimx --legs $(DEMO_LEGS) --time-budget $(DEMO_MINUTES) $(DEMO_POLISH) -o $(DEMO_DIR)/train
	$(VENV)/bin/fspgen show $(DEMO_DIR)/train/policy.json
	$(VENV)/bin/fspgen eval $(DEMO_DIR)/train/policy.json --episodes 5
	$(VENV)/bin/fspgen export --lang c $(DEMO_DIR)/train/policy.json -o $(DEMO_DIR)/export
	$(VENV)/bin/fspgen export --lang python $(DEMO_DIR)/train/policy.json -o $(DEMO_DIR)/export
	$(VENV)/bin/fspgen verify $(DEMO_DIR)/train/policy.json --lang all --target cortex-m4 --target atmega328p
	$(VENV)/bin/fspgen mcu $(DEMO_DIR)/train/policy.json --target atmega328p -o $(DEMO_DIR)/atmega328p
	$(VENV)/bin/fspgen bench $(DEMO_DIR)/train/policy.json

bench: apt setup
	$(PIP) install -q -e ".[bench]"
	$(PY) bench/env_speed.py
	$(PY) bench/expr_speed.py
	$(PY) bench/controller_table.py
	$(PY) bench/train_speed.py --legs 2 4 8 --iterations 1

clean:
	rm -rf $(VENV) runs .pytest_cache
