# Two commands on a fresh machine: `make serve` and `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install browser serve test lint bench screenshot sample-clip clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	# torch first, from the local CPU build: a looser spec pulls a multi-GB CUDA build.
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e ".[dev]"
	touch $(STAMP)

install: $(STAMP)

# Debian's Chromium + ChromeDriver drive the console tests (headless; no browser downloads).
browser:
	@command -v chromium >/dev/null && command -v chromedriver >/dev/null || \
		(DEBIAN_FRONTEND=noninteractive apt-get update -q && \
		 DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium chromium-driver)

serve: install
	$(VENV)/bin/lta-console serve

test: install browser
	$(PY) -m pytest -q --durations=15

lint: install
	$(VENV)/bin/ruff check . && $(VENV)/bin/ruff format --check .

bench: install browser
	$(PY) bench/wbc_tick.py --json out/bench_wbc_tick.json
	$(PY) bench/serve_loop.py --json out/bench_serve_loop.json
	$(PY) bench/serve_guard.py --json out/bench_serve_guard.json
	$(PY) bench/gait_tick.py --json out/bench_gait_tick.json
	$(PY) bench/gait_transitions.py --json out/bench_gait_transitions.json
	$(PY) bench/zenoh_rtt.py --json out/bench_zenoh_rtt.json

# The README's console screenshot, taken by the console test in headless Chromium.
screenshot: install browser
	LTA_SCREENSHOT=$(CURDIR)/docs/console.png $(PY) -m pytest -q tests/operator_ui/test_console.py -k renders

sample-clip: install
	$(PY) recordings/make_sample_clip.py --out recordings/sample_all_strategies.bvh

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache
