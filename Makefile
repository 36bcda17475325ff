# The two entry points of the README. Both install the Debian packages first
# (scripts/setup.sh is idempotent and silent when nothing is missing).
BUILD ?= build
JOBS ?= $(shell nproc)
GEN := $(shell command -v ninja >/dev/null 2>&1 && echo "-G Ninja")

.PHONY: setup build demo test bench clean format

setup:
	@bash scripts/setup.sh

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) $(GEN) -DCMAKE_BUILD_TYPE=Release

build: setup $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	OMP_WAIT_POLICY=PASSIVE ./$(BUILD)/dreamtown demo

test: build
	cd $(BUILD) && ctest -LE slow --output-on-failure -j $(JOBS)

bench: build
	./$(BUILD)/dreamtown bench sim

format:
	clang-format -i $$(git ls-files '*.cpp' '*.h')

clean:
	rm -rf $(BUILD)
