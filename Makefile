# Two-scale asphalt compaction: build, test and benchmark targets. `make help` lists them.
CARGO ?= cargo

.PHONY: help pipeline pipeline-stages fine fit coarse report audit clean-pipeline test stress stress-crash lint bench bench-coated bench-beds validate validate-fit validate-detection examples build clean

# The pipeline's knobs (make VAR=value): the config, its preset (quick: minutes; paper: the
# full sweep and the 150 mm mould, hours), where results go, the binaries, how many
# independent runs (sweep points, binders) go at once, and one binder for `make coarse`.
CONFIG ?= pipeline.toml
PRESET ?= quick
RESULTS ?= results
BIN ?= ./target/release
JOBS ?= 2
BINDER ?=
# BUILD= (empty) uses the binaries in BIN as they are (the end-to-end test does).
BUILD ?= build

FINE_DIR = $(RESULTS)/fine/$(PRESET)
FIT_DIR = $(RESULTS)/fit/$(PRESET)
COARSE_DIR = $(RESULTS)/compaction/$(PRESET)
REPORT = $(RESULTS)/$(if $(filter quick,$(PRESET)),REPORT.md,REPORT-$(PRESET).md)
FINE_ARGS = --config $(CONFIG) --preset $(PRESET) --out $(FINE_DIR)
REPORT_ARGS = --config $(CONFIG) --preset $(PRESET) --results $(RESULTS) --out $(REPORT)
COARSE_ARGS = --config $(CONFIG) --preset $(PRESET) --closure $(FIT_DIR)/closure.toml --out $(COARSE_DIR)

help: ## List the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk 'BEGIN{FS=":.*## "} {printf "  make %-16s %s\n", $$1, $$2}'
	@echo "  variables: CONFIG=$(CONFIG) PRESET=$(PRESET) RESULTS=$(RESULTS) JOBS=$(JOBS) BINDER=$(BINDER)"

build: ## Release build of every binary
	$(CARGO) build --release --workspace

pipeline: $(BUILD) ## Config to report: sweep -> fit -> compactor per binder -> report (PRESET=quick, ~5 min built)
	@# One pipeline per results folder: a second one started meanwhile is refused (flock,
	@# exit 75) instead of writing the same files.
	@mkdir -p $(RESULTS)
	@flock -n -E 75 $(RESULTS)/.pipeline.lock $(MAKE) --no-print-directory pipeline-stages; rc=$$?; \
	if [ $$rc = 75 ]; then echo "make pipeline: refused, another pipeline is running on $(RESULTS) (it holds $(RESULTS)/.pipeline.lock)" >&2; fi; \
	exit $$rc

pipeline-stages:
	@t0=$$(date +%s); \
	for stage in fine fit coarse report; do \
	  s=$$(date +%s); \
	  $(MAKE) --no-print-directory $$stage BUILD= || exit 1; \
	  echo "make pipeline: stage $$stage done in $$(( $$(date +%s) - s )) s"; \
	done; \
	echo "make pipeline: PRESET=$(PRESET) done in $$(( $$(date +%s) - t0 )) s; report: $(REPORT)"

fine: $(BUILD) ## Shear-cell sweep of CONFIG [fine] with PRESET, JOBS points at once, into RESULTS/fine/PRESET
	$(BIN)/shear-cell plan $(FINE_ARGS) --format ids | \
	  xargs -P $(JOBS) -I{} $(BIN)/shear-cell --threads 1 run $(FINE_ARGS) --point {} --quiet
	$(BIN)/shear-cell run $(FINE_ARGS)

fit: $(BUILD) ## closure-fit of that sweep: RESULTS/fit/PRESET/closure.toml, residuals.csv, plots/
	$(BIN)/closure-fit fit --config $(CONFIG) --sweep $(FINE_DIR)/sweep.csv \
	  --out $(FIT_DIR)/closure.toml --plots $(FIT_DIR)/plots

coarse: $(BUILD) ## Compactor for every binder (JOBS at once), or BINDER=name, with that closure, into RESULTS/compaction/PRESET
	$(if $(BINDER),$(BIN)/compactor run $(COARSE_ARGS) --binder $(BINDER),\
	  $(BIN)/compactor plan $(COARSE_ARGS) --format ids | \
	  xargs -P $(JOBS) -I{} $(BIN)/compactor --threads 1 run $(COARSE_ARGS) --binder {})
	$(BIN)/compactor summary $(COARSE_ARGS)

report: $(BUILD) ## RESULTS/REPORT.md (PRESET=quick; REPORT-PRESET.md otherwise) from the stages' outputs
	$(BIN)/report write $(REPORT_ARGS)

audit: $(BUILD) ## Walk the chain report -> compaction -> closure -> sweep; fails on any broken hash
	$(BIN)/closure-fit audit $(FIT_DIR)/closure.toml
	$(BIN)/report audit $(REPORT_ARGS)

clean-pipeline: ## Remove PRESET's pipeline outputs (sweep, fit, compaction, report): the next make pipeline recomputes them
	rm -rf $(FINE_DIR) $(FIT_DIR) $(COARSE_DIR) $(REPORT)

examples: build ## Run every scene in examples/ into results/examples/NAME/
	@for f in examples/*.toml; do n=$$(basename $$f .toml); \
	  echo "dem run $$f"; ./target/release/dem run $$f --out $(RESULTS)/examples/$$n || exit 1; done

# cargo-nextest runs the test binaries side by side (the longest are single tests of one
# thread each; cargo test runs the binaries one after the other); cargo test where it is
# not installed. There are no doctests.
NEXTEST := $(shell $(CARGO) nextest --version >/dev/null 2>&1 && echo yes)

test: ## The test suite (unit, physics and end-to-end tests; the ci profile: release without LTO)
ifeq ($(NEXTEST),yes)
	$(CARGO) nextest run --cargo-profile ci --workspace --no-tests=warn
else
	$(CARGO) test --profile ci --workspace
endif

# The fuzzers run 256 cases per parser in `make test` (seed 1); `make stress` runs
# STRESS_CASES from STRESS_SEED.
STRESS_CASES ?= 100000
STRESS_SEED ?= 2
STRESS = $(RESULTS)/stress

stress: ## Issue 9's stress suite at full size into RESULTS/stress/: parser fuzzing at STRESS_CASES per parser and the bad inputs, the stability matrix, the kill campaign, read-only and full folders, determinism (~2.5 h; STRESS_CASES=3000: ~35 min)
	@mkdir -p $(STRESS)
	@# The log is written whole (header, then the test output) and keeps the exit status.
	@PROPTEST_CASES=$(STRESS_CASES) PROPTEST_RNG_SEED=$(STRESS_SEED) $(CARGO) test --release -p stress > $(STRESS)/stress.log.part 2>&1; rc=$$?; \
	  cat $(STRESS)/stress.log.part; \
	  { echo "# make stress, $$(date -u +%FT%TZ), commit $$(git rev-parse --short HEAD 2>/dev/null), PROPTEST_CASES=$(STRESS_CASES) PROPTEST_RNG_SEED=$(STRESS_SEED), exit $$rc"; \
	    cat $(STRESS)/stress.log.part; } > $(STRESS)/stress.log && rm $(STRESS)/stress.log.part; exit $$rc
	$(BIN)/stress-matrix --out $(STRESS)
	$(MAKE) --no-print-directory stress-crash BUILD=

# Kills landed per job in the kill campaign.
STRESS_KILLS ?= 20

stress-crash: $(BUILD) ## Crash safety and determinism only (~20 min): SIGKILL campaign (STRESS_KILLS per job), read-only/full folders (root: tmpfs), 1 vs 2 threads and restarts of every binary
	python3 scripts/stress_kill.py --kills $(STRESS_KILLS) --seed $(STRESS_SEED) --bin $(BIN) --out $(STRESS)
	@# Exit 2: not root (no tmpfs mounts); said on stderr and skipped, the rest still runs.
	python3 scripts/stress_fs.py --bin $(BIN) --out $(STRESS) || [ $$? = 2 ]
	python3 scripts/stress_determinism.py --bin $(BIN) --out $(STRESS)

lint: ## rustfmt check and clippy with warnings as errors
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --release -- -D warnings

COST_PRESETS := n500_s05 n500_s1 n500_s2 n1000_s05 n1000_s1 n1000_s2 n2000_s05 n2000_s1 n2000_s2 n4000_s05 n4000_s1 n4000_s2 n4000_s4 \
  n1000_s1_k3e3 n1000_s1_k3e4 n1000_s1_dt01 n1000_s1_dt04
VAL := $(RESULTS)/validation
VAL_FIT_SWEEPS = $(VAL)/fine_collapse/all/sweep.csv $(VAL)/fine_dry/all/sweep.csv $(VAL)/fine_kone/all/sweep.csv \
  $(VAL)/fine_lowk/all/sweep.csv

validate: build ## Long validation runs (shear cell: size, dry mu(I), collapse on K, K = 1, low K, error vs cost, fits; then the compactor's detection study) into results/validation/ (~13 h)
	scripts/validate_fine.sh validation/fine_size.toml fine_size n500 n1000 n2000 n4000
	scripts/validate_fine.sh validation/fine_dry.toml fine_dry -
	scripts/validate_fine.sh validation/fine_collapse.toml fine_collapse -
	scripts/validate_fine.sh validation/fine_cost.toml fine_cost $(COST_PRESETS)
	scripts/validate_fine.sh validation/fine_highk.toml fine_highk -
	scripts/validate_fine.sh validation/fine_kone.toml fine_kone -
	scripts/validate_fine.sh validation/fine_lowk.toml fine_lowk -
	$(MAKE) validate-fit
	python3 scripts/error_vs_time.py $(VAL)
	$(MAKE) validate-detection

validate-fit: build ## closure-fit on the shear-cell validation sweeps (all free; K_0 held) into results/validation/fine_fit*/, then fine_report.md and plateau_cut/ (~1 min)
	@# The fits are a record, not a gate: a refusal (e.g. Eq. 8 not identifiable) is written into show.txt.
	@# fine_fit: every parameter free; fine_fit_k0held: K_0 held at Table 2's 0.25, as the pipeline's [fit].
	for fit in "fine_fit" "fine_fit_k0held --k-0-held 0.25"; do set -- $$fit; d=$(VAL)/$$1; shift; mkdir -p $$d; \
	  ./target/release/closure-fit fit --sweep $(VAL_FIT_SWEEPS) --out $$d/closure.toml --plots $$d/plots \
	    --bootstrap 200 "$$@" > $$d/show.txt.part 2>&1; echo "closure-fit exit status: $$?" >> $$d/show.txt.part; \
	  mv $$d/show.txt.part $$d/show.txt; done
	python3 scripts/fine_validation_report.py $(VAL)
	@# What the default sweep loses without its costliest quasi-static points (results/validation/plateau_cut/).
	python3 scripts/plateau_cut.py

validate-detection: build ## The coarse scale's detection study (validation/detection.toml: pressure, speed-up and binder contrasts on common fillings, 8 seeds, 100 gyrations) into results/validation/detection/ (about 3.5 h on 2 cores; resumable)
	./target/release/compactor study --config validation/detection.toml --out $(VAL)/detection --jobs $(JOBS)

# The reference beds (bench/README.md): 1.0-1.5 mm spheres poured and settled by `dem make-bed`
# (seeded, so every machine makes the same bytes), with their LIGGGHTS data files.
BEDS = target/bench-beds
REFERENCE_SIZES = {"distribution":"uniform","min_m":1.0e-3,"max_m":1.5e-3}

bench-beds: build ## The reference beds of the benchmark into target/bench-beds/ (made once, a few minutes)
	@mkdir -p $(BEDS)
	@[ -f $(BEDS)/reference_20000.txt ] || ./target/release/dem make-bed --sizes-json '$(REFERENCE_SIZES)' \
	  --count 20000 --side-m 0.04 --seed 1 --out $(BEDS)/reference_20000.txt --lammps-data $(BEDS)/reference_20000.lig.data
	@[ -f $(BEDS)/reference_5000.txt ] || ./target/release/dem make-bed --sizes-json '$(REFERENCE_SIZES)' \
	  --count 5000 --side-m 0.02 --seed 1 --out $(BEDS)/reference_5000.txt --lammps-data $(BEDS)/reference_5000.lig.data

bench: bench-beds ## dem vs LIGGGHTS side by side + the throughput matrix on the reference beds (~6 min, +7 once for the polydisperse beds; writes results/bench/)
	python3 scripts/bench.py --repeats 3

# The coated 150 mm gyration against the engine at BASE_COMMIT (docs/performance.md): a paper-
# preset run of gnp_0.0 kept after its first gyration (the filling is made once: hours on 2
# cores; resumable), written as a dem scene of 3 gyrations, timed by both builds.
BENCH_COATED ?= target/bench-coated
BASE_COMMIT ?= 721b658
bench-coated: build bench-beds ## The 150 mm coated gyration and the lubricated reference bed side by side with dem at BASE_COMMIT (scripts/bench_coated.py; hours once for the filling, then ~1 h); writes results/bench/coated_150mm/
	@# The scene is made once (delete it to make it again from the run's next gyration).
	[ -f $(BENCH_COATED)/gnp_0.0.toml ] || { ./target/release/compactor run --preset paper --binder gnp_0.0 \
	  --out $(BENCH_COATED)/run --stop-after-gyrations 1 && ./target/release/compactor bench-scene --preset paper \
	  --binder gnp_0.0 --out $(BENCH_COATED)/run --gyrations 3 --scene $(BENCH_COATED)/gnp_0.0.toml; }
	python3 scripts/bench_coated.py --scene $(BENCH_COATED)/gnp_0.0.toml --base-commit $(BASE_COMMIT) \
	  --threads 2 --rounds 3 --variants 1:1,10:1,1:2,4:2 --out results/bench/coated_150mm

clean: ## Remove build products (results/ are kept)
	$(CARGO) clean
