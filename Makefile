# Two commands on a fresh machine: `make serve` and `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install browser serve test lint bench screenshot sample-clip clean lerobot-check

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
	$(PY) bench/mocap_latency.py --json out/bench_mocap_latency.json
	$(PY) bench/zenoh_rtt.py --json out/bench_zenoh_rtt.json

# The README's console screenshot, taken by the console test in headless Chromium.
screenshot: install browser
	LTA_SCREENSHOT=$(CURDIR)/docs/console.png $(PY) -m pytest -q tests/operator_ui/test_console.py -k renders

sample-clip: install
	$(PY) recordings/make_sample_clip.py --out recordings/sample_all_strategies.bvh

# A recorded dataset loaded by LeRobot 0.6.1 itself (not part of `make test`): its own venv,
# Python >= 3.12, lerobot --no-deps plus its dataset requirements without its torch / numpy /
# torchvision pins (they would downgrade ours). Writes out/lerobot-check/result.json.
LEROBOT_PYTHON ?= $(shell command -v python3.12 || command -v python3.13 || ls /root/.pyenv/versions/3.12*/bin/python3.12 2>/dev/null | head -1)
LEROBOT_VENV := out/lerobot-venv
$(LEROBOT_VENV)/.installed:
	@test -n "$(LEROBOT_PYTHON)" || (echo "lerobot-check: needs Python >= 3.12 (set LEROBOT_PYTHON)"; exit 1)
	$(LEROBOT_PYTHON) -m venv $(LEROBOT_VENV)
	$(LEROBOT_VENV)/bin/pip install -q --no-deps lerobot==0.6.1
	$(LEROBOT_VENV)/bin/pip install -q torch==2.13.0 torchvision
	$(LEROBOT_VENV)/bin/pip install -q "datasets>=4.8,<5" "pandas>=2,<3" "pyarrow>=21,<30" "av>=15,<16" \
		"jsonlines>=4,<5" "draccus>=0.11.6,<0.12" "einops>=0.8,<0.9" "safetensors>=0.4.3,<1" \
		"huggingface-hub>=1.6,<2" "packaging>=24.2,<26" "termcolor>=2.4,<4" "tqdm>=4.66,<5" "Pillow>=10,<13" \
		"gymnasium>=1.1.1,<2" "requests>=2.32,<3"
	touch $@

lerobot-check: install $(LEROBOT_VENV)/.installed
	rm -rf out/lerobot-check/ds
	MUJOCO_GL=egl $(VENV)/bin/lta-console record --mocap replay:recordings/sample_all_strategies.bvh \
		--task "follow the operator" --episodes 2 --episode-time-s 3 --root out/lerobot-check/ds
	$(VENV)/bin/lta-console dataset check out/lerobot-check/ds
	$(LEROBOT_VENV)/bin/python scripts/lerobot_check.py out/lerobot-check/ds --json out/lerobot-check/result.json

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache
