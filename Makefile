# Two commands do all set-up on a fresh machine: `make demo` and `make test` (README).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
TORCH_VERSION := 2.13.0
# Where a CPU-only machine without a local wheel gets a CPU build of torch (PyPI's is CUDA).
TORCH_CPU_INDEX ?= https://download.pytorch.org/whl/cpu
DEMO_OUT ?= out/demo
PYTEST_ARGS ?=

.PHONY: install demo test test-slow clean

install: $(STAMP)

# On a machine without an NVIDIA GPU, torch goes in first as a CPU build: the project's own
# `torch>=2.4` is then already satisfied and pip never fetches the multi-GB CUDA build. A local
# torch wheel (a machine's find-links) is used when pip finds one offline; its dependencies come
# from the usual index. Elsewhere the wheel comes from PyTorch's CPU index.
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	@if ! command -v nvidia-smi >/dev/null 2>&1 && ! $(BIN)/python -c "import torch" 2>/dev/null; then \
	  echo "no NVIDIA GPU found: installing the CPU build of torch $(TORCH_VERSION)"; \
	  wheels=$$(mktemp -d); \
	  if $(BIN)/python -m pip download -q --no-deps --no-index -d $$wheels "torch==$(TORCH_VERSION)" 2>/dev/null; then \
	    $(BIN)/python -m pip install -q $$wheels/torch-*.whl; \
	  else \
	    $(BIN)/python -m pip install -q "torch==$(TORCH_VERSION)" --index-url $(TORCH_CPU_INDEX) --extra-index-url https://pypi.org/simple; \
	  fi; rm -rf $$wheels; \
	fi
	$(BIN)/python -m pip install -q -e ".[test,diffusion,ray]"
	touch $(STAMP)

demo: install
	$(BIN)/tailor generate -o $(DEMO_OUT)

# pytest exits 5 when it collected no test; that is a broken suite, not a pass. The pytest script
# (not `python -m pytest`) keeps the checkout root off sys.path: its kernels/ folder would shadow
# the `kernels` package that transformers imports.
test: install
	@$(BIN)/ruff check . || exit 1
	@$(BIN)/pytest $(PYTEST_ARGS); rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "pytest collected no tests: failing on purpose"; exit 1; fi; exit $$rc

# The acceptance runs too long for every CI run (full template x body matrix, default-setting avatars).
test-slow: install
	$(BIN)/pytest -m slow $(PYTEST_ARGS)

clean:
	rm -rf $(VENV) out .pytest_cache
