# vfas: the two commands a new user needs are `make demo` and `make test`.
# Each installs missing Debian packages, configures and builds incrementally.

BUILD_DIR ?= build
JOBS ?= $(shell nproc)
OUT_DIR ?= out

.PHONY: all deps configure build demo test test-long bench clean

all: build

deps:
	@bash scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release > $(BUILD_DIR).configure.log 2>&1 || (cat $(BUILD_DIR).configure.log; exit 1)

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# The default closed-loop handover; writes a video and a JSON summary into $(OUT_DIR)/.
demo: build
	@mkdir -p $(OUT_DIR)
	$(BUILD_DIR)/app/vfas run scenarios/demo_handover.yaml --video $(OUT_DIR)/demo_handover.mp4 --json $(OUT_DIR)/demo_handover.json
	@echo "video: $(OUT_DIR)/demo_handover.mp4"
	@echo "summary: $(OUT_DIR)/demo_handover.json"

# The whole suite (long experiments carry the ctest label "long" and run with `make test-long`).
test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS) -LE long

test-long: build
	cd $(BUILD_DIR) && ctest --output-on-failure -L long

bench: build
	@for b in $(BUILD_DIR)/bench/bench_*; do echo "== $$b"; $$b; done

clean:
	rm -rf $(BUILD_DIR) $(BUILD_DIR).configure.log
