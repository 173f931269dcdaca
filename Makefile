# fspgen — the README's two commands: `make demo` and `make test`.
# Both set up everything they need: Debian toolchains, .venv, torch (CPU) first, then the project.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip
APT_PACKAGES := gcc make cmake gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm gcc-avr avr-libc binutils-avr simavr arduino-builder arduino-core-avr
DEMO_DIR ?= runs/demo
# make demo's training is `--budget demo` (fspgen/train/fsp/__init__.py): a work budget, so it finds the same
# policy on every machine, only later on a slower one.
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

$(VENV)/.installed: pyproject.toml setup.py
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
	$(VENV)/bin/fspgen train --method fsp-dimx --legs 4 --budget demo -o $(DEMO_DIR)/train
	$(VENV)/bin/fspgen show $(DEMO_DIR)/train/policy.json
	$(VENV)/bin/fspgen eval $(DEMO_DIR)/train/policy.json --episodes 10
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
