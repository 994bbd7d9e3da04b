# envlex — every target that needs the package runs `setup` first.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
WORDNET_STAMP := build/nltk_data/.wordnet
SYSTEM_STAMP := build/.system-packages
export NLTK_DATA := $(CURDIR)/build/nltk_data

.PHONY: setup test eval demo bench lint corpus check-domain check-planning serve screenshot clean

setup: $(STAMP) $(WORDNET_STAMP) $(SYSTEM_STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[dev]'
	touch $@

# WordNet 3.0 from Debian, arranged as an nltk data directory inside build/.
$(WORDNET_STAMP): tools/setup_wordnet.sh
	bash tools/setup_wordnet.sh build/nltk_data
	touch $@

# Graphviz (pictures), Chromium and its driver (browser tests) from Debian, via apt-get.
$(SYSTEM_STAMP): tools/setup_system.sh
	bash tools/setup_system.sh
	mkdir -p build && touch $@

test: setup
	$(BIN)/python -m pytest -q

# The web app on http://127.0.0.1:8000/ (envlex serve --help for the options).
serve: setup
	$(BIN)/envlex serve

# docs/serve-page.png, the README's picture of the page: the browser test takes it.
screenshot: setup
	$(BIN)/python -m pytest -q tests/test_browser.py -k page
	cp build/screenshots/serve-page.png docs/serve-page.png

# Table 3, then (when VEIL-500 is found) the new-verb protocol on the training texts' dev split.
eval: setup
	$(BIN)/envlex eval
	@if $(BIN)/envlex corpus check --quiet >/dev/null 2>&1; then \
		echo "envlex new-verbs (training texts only; docs/model.md):"; \
		$(BIN)/envlex new-verbs --quiet; \
	fi

demo: setup
	$(BIN)/envlex demo

# Byte-compiled first, as an installed package is: the timings are of envlex, not of compiling it.
bench: setup
	$(BIN)/python -m compileall -q src
	$(BIN)/python -m envlex.bench

# VEIL-500 from its two public repositories into data/veil500/, checked against the manifest.
corpus: setup
	$(BIN)/envlex corpus fetch

# ruff, the type checker on src/, and the layout check (imports flow one way, no cycles,
# files under 500 lines; tests/test_architecture.py).
lint: setup
	$(BIN)/ruff check src tests
	$(BIN)/mypy
	$(BIN)/python -m pytest -q tests/test_architecture.py

check-domain: setup
	$(BIN)/envlex check-domain

check-planning: setup
	$(BIN)/envlex check-planning

clean:
	rm -rf $(VENV) build .cache
