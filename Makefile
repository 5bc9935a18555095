# Two commands do all the set-up (see README): `make run` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl

.PHONY: setup run test clean

$(STAMP): pyproject.toml scripts/system-deps.sh
	./scripts/system-deps.sh
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --disable-pip-version-check --upgrade pip
	$(BIN)/pip install --quiet --disable-pip-version-check -e '.[viz,dev,latent,cluster]'
	$(BIN)/python -c "from alp3d_core.robot.assets import panda_dir; print('Panda model:', panda_dir())"
	touch $(STAMP)

setup: $(STAMP)

run: $(STAMP)
	$(BIN)/alp3d live

test: $(STAMP)
	$(BIN)/ruff check alp3d_cli alp3d_core alp3d_viz tests
	$(BIN)/mypy
	./scripts/run-tests.sh $(BIN)/python

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache artifacts
