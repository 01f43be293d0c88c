# The two commands a user needs: `make demo` and `make test`.
SHELL := /bin/bash
export PATH := /usr/bin:$(PATH)
BIN := build/ws/devel/lib/cmhanet_ros
DATA ?= $(if $(wildcard ../shared/data/7scenes-redkitchen),../shared/data,)

.PHONY: setup build test demo bench clean format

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

format:
	clang-format -i $$(git ls-files '*.cpp' '*.hpp')

clean:
	rm -rf build
