# Two-scale asphalt compaction: build, test and benchmark targets. `make help` lists them.
CARGO ?= cargo
RESULTS := results

.PHONY: help pipeline fine fit test lint bench validate validate-coarse examples build clean
PRESET ?= quick

help: ## List the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk 'BEGIN{FS=":.*## "} {printf "  make %-10s %s\n", $$1, $$2}'

build: ## Release build of every binary
	$(CARGO) build --release --workspace

pipeline: build ## The end-to-end pipeline (today: the fine-scale sweep and the dem examples; see README)
	@echo "make pipeline: not yet end to end (issue 7): closure-fit exists (make fit) and the compactor has a"
	@echo "first run (compactor run, hours on the default mould; README), neither is chained here yet."
	@echo "Running: the shear-cell sweep (preset $(PRESET)) and the dem example scenes."
	$(MAKE) fine
	$(MAKE) examples

fine: build ## Shear-cell sweep of pipeline.toml [fine] (PRESET=quick by default; PRESET= for the full sweep)
	./target/release/shear-cell run --config pipeline.toml $(if $(PRESET),--preset $(PRESET)) --out $(RESULTS)/fine/$(if $(PRESET),$(PRESET),default)

fit: build ## closure-fit on the sweep of PRESET (results/fit/PRESET/: closure.toml, residuals.csv, plots/)
	./target/release/closure-fit fit --config pipeline.toml --sweep $(RESULTS)/fine/$(if $(PRESET),$(PRESET),default)/sweep.csv \
	  --out $(RESULTS)/fit/$(if $(PRESET),$(PRESET),default)/closure.toml --plots $(RESULTS)/fit/$(if $(PRESET),$(PRESET),default)/plots

examples: build ## Run every scene in examples/ into results/examples/NAME/
	@for f in examples/*.toml; do n=$$(basename $$f .toml); \
	  echo "dem run $$f"; ./target/release/dem run $$f --out $(RESULTS)/examples/$$n || exit 1; done

test: ## The test suite, release mode (unit, physics and end-to-end tests)
	$(CARGO) test --release --workspace

lint: ## rustfmt check and clippy with warnings as errors
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --release -- -D warnings

COST_PRESETS := n500_s05 n500_s1 n500_s2 n1000_s05 n1000_s1 n1000_s2 n2000_s05 n2000_s1 n2000_s2 n4000_s05 n4000_s1 n4000_s2 n4000_s4
VAL := $(RESULTS)/validation

validate: build ## Long validation runs (shear cell: size, dry mu(I), collapse on K, error vs cost, fit; compactor sensitivity) into results/validation/ (~2 h)
	scripts/validate_fine.sh validation/fine_size.toml fine_size n500 n1000 n2000 n4000
	scripts/validate_fine.sh validation/fine_dry.toml fine_dry -
	scripts/validate_fine.sh validation/fine_collapse.toml fine_collapse -
	scripts/validate_fine.sh validation/fine_cost.toml fine_cost $(COST_PRESETS)
	scripts/validate_fine.sh validation/fine_highk.toml fine_highk -
	mkdir -p $(VAL)/fine_fit
	@# The fit is a record, not a gate: a refusal (e.g. Eq. 8 not identifiable) is written into show.txt.
	./target/release/closure-fit fit --sweep $(VAL)/fine_collapse/all/sweep.csv $(VAL)/fine_dry/all/sweep.csv \
	  --out $(VAL)/fine_fit/closure.toml --plots $(VAL)/fine_fit/plots --bootstrap 200 \
	  > $(VAL)/fine_fit/show.txt.part 2>&1; echo "closure-fit exit status: $$?" >> $(VAL)/fine_fit/show.txt.part; \
	  mv $(VAL)/fine_fit/show.txt.part $(VAL)/fine_fit/show.txt
	python3 scripts/fine_validation_report.py $(VAL)
	$(MAKE) validate-coarse

validate-coarse: build ## Compactor sensitivity to the levers and the eta mapping (~80 min) into results/validation/coarse_sensitivity/
	scripts/validate_coarse.sh

bench: build ## dem vs LIGGGHTS side by side on shared/bench (writes results/bench/)
	scripts/bench_vs_liggghts.sh 3 2000

clean: ## Remove build products (results/ are kept)
	$(CARGO) clean
