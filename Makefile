# gimbal's two commands:
#   make run    install what is missing, build, run the main job on the built-in default
#   make test   install, build, run every test (release, then ASan + UBSan, then the threaded
#               ones under TSan), check the install
# and helpers: make build, make asan, make tsan, make consumer, make fuzz, make bench, make format(-check),
# make clean.

JOBS ?= $(shell nproc)
FUZZ_SECONDS ?= 12
CMAKE_BUILD = cmake --build --preset

.PHONY: data all run test build asan tsan consumer fuzz bench format format-check clean bootstrap

all: build

bootstrap:
	@scripts/bootstrap

data:
	@scripts/fetch-data

build: bootstrap
	@cmake --preset release >/dev/null
	@$(CMAKE_BUILD) release -j $(JOBS)

# The showcase flat, Gouraud and Phong side by side, lit by a directional, a point and a spot light.
run: build
	./build/release/apps/gimbal render builtin:showcase --out showcase.png --size 640x480 \
	  --shading flat,gouraud,phong

test: build data
	ctest --preset release -j $(JOBS)
	$(MAKE) --no-print-directory format-check
	$(MAKE) --no-print-directory asan
	$(MAKE) --no-print-directory tsan
	$(MAKE) --no-print-directory consumer
	$(MAKE) --no-print-directory fuzz

asan: bootstrap data
	@cmake --preset asan >/dev/null
	@$(CMAKE_BUILD) asan -j $(JOBS)
	ctest --preset asan -j $(JOBS)

# The scheduler's tests and the renderer's, which run it with several threads.
tsan: bootstrap data
	@cmake --preset tsan >/dev/null
	@$(CMAKE_BUILD) tsan -j $(JOBS)
	ctest --preset tsan -j $(JOBS)

consumer: build
	scripts/check-consumer build/release

fuzz: build data
	scripts/fuzz-smoke $(FUZZ_SECONDS)

bench: build data
	./build/release/bench/gimbal_bench_math
	./build/release/bench/gimbal_bench_load
	./build/release/bench/gimbal_bench_raster
	./build/release/bench/gimbal_bench_collide
	./build/release/bench/gimbal_bench_trace
	./build/release/bench/gimbal_bench_sweep
	./build/release/bench/gimbal_bench_bsp
	bench/view_bench.sh build/release/apps/gimbal

format:
	git ls-files --cached --others --exclude-standard '*.hpp' '*.cpp' | xargs clang-format -i

format-check: bootstrap
	@git ls-files --cached --others --exclude-standard '*.hpp' '*.cpp' | xargs clang-format --dry-run -Werror && echo "format: clean"

clean:
	rm -rf build
