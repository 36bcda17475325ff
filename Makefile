# The two entry points of the README. Both install the Debian packages first
# (scripts/setup.sh is idempotent and silent when nothing is missing).
BUILD ?= build
JOBS ?= $(shell nproc)
GEN := $(shell command -v ninja >/dev/null 2>&1 && echo "-G Ninja")

.PHONY: setup build demo test sanitize fuzz bench clean format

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

# The torch-free libraries and their tests under ASan + UBSan + LSan (clang),
# then the libFuzzer targets' short seeded runs (docs/testing.md).
SAN_BUILD ?= build-sanitize
SAN_ENV := ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1:check_initialization_order=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp:print_suppressions=0

$(SAN_BUILD)/CMakeCache.txt:
	cmake -S . -B $(SAN_BUILD) $(GEN) -DCMAKE_BUILD_TYPE=Debug -DDT_SANITIZE=ON \
	  -DCMAKE_CXX_COMPILER=clang++-14

sanitize: setup $(SAN_BUILD)/CMakeCache.txt
	$(SAN_ENV) cmake --build $(SAN_BUILD) -j $(JOBS)
	cd $(SAN_BUILD) && $(SAN_ENV) ctest -LE fuzz --output-on-failure -j $(JOBS)

fuzz: setup $(SAN_BUILD)/CMakeCache.txt
	$(SAN_ENV) cmake --build $(SAN_BUILD) -j $(JOBS)
	cd $(SAN_BUILD) && $(SAN_ENV) ctest -L fuzz --output-on-failure -j $(JOBS)

bench: build
	./$(BUILD)/dreamtown bench sim

format:
	clang-format -i $$(git ls-files '*.cpp' '*.h')

clean:
	rm -rf $(BUILD) $(SAN_BUILD)
