# The two commands a user needs: `make demo` and `make test`.
SHELL := /bin/bash
export PATH := /usr/bin:$(PATH)
BIN := build/ws/devel/lib/cmhanet_ros
DATA ?= $(if $(wildcard ../shared/data/7scenes-redkitchen),../shared/data,)

.PHONY: setup build test demo bench train export ablations fuzz sanitize tsan clean format

setup:
	scripts/setup.sh

build: setup
	scripts/build.sh

test: setup
	scripts/test.sh

demo: build
	scripts/demo.sh

bench: build
	bench/run_bench.sh $(DATA)

# Training (hours on this CPU; see doc/training.md). Continues from the last
# checkpoint (training/runs/default/last.pt, else the committed models/checkpoint.pt).
train: build
	scripts/with_ros.sh /usr/bin/python3 -m training.train --resume $(ARGS)

# TorchScript model for the C++ runtime from the best checkpoint of the run.
export: build
	scripts/with_ros.sh /usr/bin/python3 -m training.export --checkpoint training/runs/default/best.pt --out models/cmhanet.pt

# Retrained ablations (the full model; image branch, aggregation attention or
# hybrid attention off), each STEPS steps (default 1000) from models/checkpoint.pt
# at the same learning rate: models/ablations/. `ABLATIONS=1 make bench` runs them.
ablations: build
	scripts/train_ablations.sh

# libFuzzer targets (test/fuzz) for FUZZ_SECONDS each (default 120).
fuzz: build
	scripts/fuzz.sh

# The gtests under AddressSanitizer + UndefinedBehaviorSanitizer (own build in build/sanitize).
sanitize: setup
	scripts/sanitize.sh address

# The node under ThreadSanitizer (own build in build/tsan) in the concurrency rostest.
tsan: setup build
	scripts/sanitize.sh thread

format:
	clang-format -i $$(git ls-files '*.cpp' '*.hpp')

clean:
	rm -rf build
