# Two commands do all setup on a fresh machine: `make run` and `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

# `make run`: PPO on AmphibianHunt-v2, the standard tier (TIMESTEPS env steps), then its evaluation against the
# servo, random and the committed v2 reference model on 200 held-out episodes: 2 min 28 s the first time, 1 min
# 58 s to 2 min 6 s after (their rows cached) on 2 cores over 5 training seeds (2026-12-25, results/make_run.json,
# benchmarks/make_run_seeds.py).
TIMESTEPS ?= 800000
EPISODES ?= 200
RUN_DIR ?= runs/make-run
REFS := $(wildcard models/ppo-standard-v2.zip)
empty :=
space := $(empty) $(empty)
REF_AGENTS := $(subst $(space),,$(foreach m,$(REFS),,$(firstword $(subst -, ,$(notdir $(m))))=$(m)))

.PHONY: run test lint bench regen clean demo sweep benchmark

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	# torch first and pinned: its CPU build lies on this machine's disk; an unpinned torch pulls CUDA.
	$(PY) -m pip install --quiet torch==2.13.0
	$(PY) -m pip install --quiet -e '.[dev,torchrl,sweep,rllib]'
	touch $(STAMP)

run: $(STAMP)
	$(PY) train.py --algo ppo --env AmphibianHunt-v2 --timesteps $(TIMESTEPS) --eval-every 400000 --run-dir $(RUN_DIR) --force
	$(PY) evaluate.py --agents servo,random,ppo=$(RUN_DIR)/model.zip$(REF_AGENTS) --env AmphibianHunt-v2 \
		--episodes $(EPISODES) --seed 10000 --out reports/make-run

# `make sweep SWEEP=ppo-quick`: a grid of configs/sweeps/$(SWEEP).yaml on Ray Tune, then its report across seeds
SWEEP ?= ppo-quick
# (a trial that failed after its retries, exit 1, still leaves the others' report; the exit status is kept)
sweep: $(STAMP)
	status=0; $(PY) train.py --sweep configs/sweeps/$(SWEEP).yaml --run-dir runs/sweeps/$(SWEEP) || status=$$?; \
	if [ $$status -le 1 ]; then $(PY) evaluate.py --sweep runs/sweeps/$(SWEEP) --out reports/sweep-$(SWEEP); fi; \
	exit $$status

# `make benchmark`: the benchmark's grids (configs/sweeps/benchmark-*.yaml), each resumable (stopped, the same
# command finishes it from its checkpoints; a trial that failed after its retries, exit 1, does not stop the
# rest, and the target exits 1 at the end), then results/, the reference models in models/ and the headline
# tables (README, docs/benchmark.md) from all of them: days on 2 cores (docs/benchmark.md, "Results across
# seeds"); the evaluations are cached in runs/eval_cache/
BENCH_SWEEPS := benchmark-ppo-base benchmark-ppo benchmark-sac benchmark-pixels benchmark-measurements benchmark-robust \
	benchmark-ppo-base-v2 benchmark-ppo-v2
benchmark: $(STAMP)
	worst=0; for s in $(BENCH_SWEEPS); do $(PY) train.py --sweep configs/sweeps/$$s.yaml; st=$$?; \
		[ $$st -le 1 ] || exit $$st; [ $$st -eq 0 ] || worst=$$st; done; \
	$(PY) evaluate.py --benchmark $(addprefix runs/sweeps/,$(BENCH_SWEEPS)) --robustness 0,0.5,1 \
		--robustness-runs 3 --out results --export-models models --verify-seed 20000 || exit $$?; \
	$(PY) -m pipeline.headline || exit $$?; exit $$worst

demo: $(STAMP)
	$(PY) -m envs.creature.demo

# (the kernels compile once into numba's cache first: otherwise each test worker and each CLI a test starts
# compiles them again, minutes on a fresh checkout)
test: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m pipeline.warm_cache
	$(PY) -m pytest -n 2 --dist loadgroup -q

lint: $(STAMP)
	$(PY) -m ruff check .

bench: $(STAMP)
	$(PY) benchmarks/bench_dynamics.py
	$(PY) benchmarks/bench_vision.py
	$(PY) benchmarks/bench_env.py

regen: $(STAMP)
	$(PY) -m envs.creature.codegen
	# numba's cache does not see a callee's new source: drop it, so every kernel compiles anew
	find envs -name '*.nb[ic]' -delete

clean:
	rm -rf $(VENV) .pytest_cache
