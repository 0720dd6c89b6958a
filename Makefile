# One-command entry points. Each target first installs the Debian packages it needs.
#   make run    build and render the bundled default scene, print stats and timings
#   make test   build and run the unit suite (Release, tests and examples at -O1, 4 tree
#               configurations, no bench tools; MATRIX=full: -O3, all 40 and the bench tools,
#               which CI runs with the bench tools and examples at -O1)
#   make bench  run the quick benchmark and write bench/results/ (BENCH=full: the whole matrix, ~1 h)
#   make fuzz   fuzz the OFF reader and the queries on what it reads (clang, ASan+UBSan), FUZZ_SECONDS
#   make soak   random scenes at random scales against the brute force, SOAK_SECONDS on seed SOAK_SEED
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
MATRIX ?= few
BENCH ?= quick
BENCH_ARGS ?=
PACKAGES = cmake g++ make pkgconf libglm-dev catch2 libbenchmark-dev
BENCH_PACKAGES = libembree-dev python3-matplotlib
FUZZ_PACKAGES = clang libclang-rt-dev
FUZZ_SECONDS ?= 120
FUZZ_ARGS ?=
SOAK_SECONDS ?= 300
SOAK_SEED ?= $(shell date +%s)

.PHONY: run test bench fuzz soak deps bench-deps configure clean

deps:
	@PACKAGES="$(PACKAGES)" ./scripts/install-deps.sh

bench-deps:
	@PACKAGES="$(PACKAGES) $(BENCH_PACKAGES)" ./scripts/install-deps.sh

configure:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DBVH_EXAMPLES_OPTIMISATION= $(CMAKE_FLAGS)

test: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DBVH_BUILD_TESTS=ON -DBVH_TEST_MATRIX=$(MATRIX) \
	    -DBVH_BUILD_BENCH=$(if $(filter full,$(MATRIX)),ON,OFF) -DBVH_EXAMPLES_OPTIMISATION=$(if $(filter full,$(MATRIX)),,-O1) \
	    $(CMAKE_FLAGS)
	cmake --build $(BUILD) -j $(JOBS)
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

run: deps configure
	cmake --build $(BUILD) -j $(JOBS) --target raycast
	./scripts/run-default-scene.sh $(BUILD)

bench: bench-deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DBVH_BUILD_BENCH=ON $(CMAKE_FLAGS)
	cmake --build $(BUILD) -j $(JOBS) --target bvh_bench bvh_cold_build bvh_cold_build_baseline bvh_trace_probe bvh_trace_probe_baseline bvh_animate bvh_instances
	./bench/run.sh $(BUILD) $(if $(filter full,$(BENCH)),--full) $(BENCH_ARGS)

# New inputs go to $(BUILD)-fuzz/corpus; the seeds in tests/fuzz/corpus are only read.
fuzz:
	@PACKAGES="$(PACKAGES) $(FUZZ_PACKAGES)" ./scripts/install-deps.sh
	CXX=clang++ cmake -S . -B $(BUILD)-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBVH_BUILD_FUZZ=ON \
	    -DBVH_BUILD_TESTS=OFF -DBVH_BUILD_EXAMPLES=OFF -DBVH_BUILD_BENCH=OFF $(CMAKE_FLAGS)
	cmake --build $(BUILD)-fuzz -j $(JOBS) --target bvh_off_fuzz
	mkdir -p $(BUILD)-fuzz/corpus
	$(BUILD)-fuzz/bvh_off_fuzz $(BUILD)-fuzz/corpus tests/fuzz/corpus -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 $(FUZZ_ARGS)

# A failure prints the seed, the scene and the ray in hex floats: SOAK_SEED=<seed> repeats it.
soak: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DBVH_BUILD_TESTS=ON $(CMAKE_FLAGS)
	cmake --build $(BUILD) -j $(JOBS) --target bvh_soak
	$(BUILD)/tests/bvh_soak --seconds $(SOAK_SECONDS) --seed $(SOAK_SEED)

clean:
	rm -rf $(BUILD) $(BUILD)-fuzz
