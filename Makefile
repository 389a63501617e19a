# The two commands of README.md, `make figures` and `make test`, and `make report` (HTML of the
# executed notebooks in build/notebooks: build/report/index.html).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
PROFILE ?= quick

.PHONY: env deep figures report test lint clean

env: $(STAMP)

# JupyterLab's kernels get CurveZMQ keys from the server (tools/jupyter_server_config.json), so
# they do not warn that their TCP traffic is unencrypted; the kernels are warmed once.
$(STAMP): environment.txt pyproject.toml tools/jupyter_server_config.json
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r environment.txt
	$(PY) -m pip install --quiet --no-deps -e .
	$(PY) -m ipykernel install --sys-prefix --name python3 >/dev/null
	mkdir -p $(VENV)/etc/jupyter
	cp tools/jupyter_server_config.json $(VENV)/etc/jupyter/jupyter_server_config.json
	$(PY) -m hosekit.run --warm-up
	touch $(STAMP)

# The optional deep-RL extra (Stable-Baselines3, CPU-only PyTorch) on top of the environment.
deep: env
	$(PY) -m pip install --quiet -r environment-deep.txt

figures: env
	$(PY) -m hosekit.run --profile $(PROFILE)

report: env
	$(PY) -m hosekit.report build/notebooks build/report

# Lints first: a ruff error fails `make test` (and so .ci/run) before any test runs.
test: env
	$(VENV)/bin/ruff check hosekit tests benchmarks
	$(PY) -m pytest -n 2 --dist loadgroup

lint: env
	$(VENV)/bin/ruff check hosekit tests benchmarks

clean:
	rm -rf build
