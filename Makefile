# One-command entry points. Each target first installs the Debian packages it needs.
#   make run    build and render the bundled default scene, print stats and timings
#   make test   build and run the unit suite (Release)
#   make bench  run the quick benchmark and write bench/results/ (BENCH=full: the whole matrix, ~1 h)
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
BENCH ?= quick
BENCH_ARGS ?=
PACKAGES = cmake g++ make libglm-dev catch2 libbenchmark-dev
BENCH_PACKAGES = libembree-dev python3-matplotlib

.PHONY: run test bench deps bench-deps configure clean

deps:
	@PACKAGES="$(PACKAGES)" ./scripts/install-deps.sh

bench-deps:
	@PACKAGES="$(PACKAGES) $(BENCH_PACKAGES)" ./scripts/install-deps.sh

configure:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

test: deps configure
	cmake --build $(BUILD) -j $(JOBS)
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

run: deps configure
	cmake --build $(BUILD) -j $(JOBS) --target raycast
	./scripts/run-default-scene.sh $(BUILD)

bench: bench-deps configure
	cmake --build $(BUILD) -j $(JOBS) --target bvh_bench bvh_cold_build bvh_trace_probe
	./bench/run.sh $(BUILD) $(if $(filter full,$(BENCH)),--full) $(BENCH_ARGS)

clean:
	rm -rf $(BUILD)
