# Convenience targets; the README's set-up commands are scripts/run demo|test.
BUILD ?= build

.PHONY: demo test bench asan fuzz clean
demo:
	scripts/run demo
test:
	scripts/run test
bench:
	scripts/bench $(BUILD)
asan:
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DEVLINK_SANITIZE=address,undefined -DEVLINK_BUILD_BENCH=OFF >/dev/null
	cmake --build build-asan -j $$(nproc)
	ctest --test-dir build-asan --output-on-failure -j $$(nproc)
fuzz:
	scripts/fuzz 60
clean:
	rm -rf $(BUILD) build-asan build-fuzz
