# bsphull — build, test, sanitize, bench, fuzz, install.
#
#   make            runtime libbsphull (static + shared), libbsphull_compile, the tool (build/)
#   make test       the cmocka suite and the symbol check (needs cmocka, pkg-config)
#   make test-demo  the demo's tests (installs OSMesa, GLFW, libpng, Xvfb, ffmpeg)
#   make check      the suite under ASan + UBSan (build-san/)
#   make bench      benchmarks, name=value lines (with Embree and Bullet when present)
#   make bench-chart   tests/bench/chart.png for the README, from one make bench run (gnuplot)
#   make bench-splitters  the cost splitter beside the balance splitter (counts, bench, rival)
#   make bench-counts  per-query instructions, cache misses, branch misses (callgrind)
#   make bench-deps libembree-dev and libbullet-dev for the rival bench
#   make fuzz       libFuzzer targets, bounded time (FUZZ_SECONDS each)
#   make soak       long property runs (tests/soak/soak_*.c), name=value lines
#   make test-levels   every OpenArena level (installs openarena-data) against brute force
#   make coverage   the suite built with --coverage; line and branch coverage of src/
#   make example    compile the bundled sample level and query it
#   make demo       record a simulation and render it offscreen into demo/out/demo.mp4
#   make install    PREFIX=/usr/local DESTDIR= : headers, libs, tool, .pc files

SHELL   := /bin/bash
CC      ?= cc
PREFIX  ?= /usr/local
DESTDIR ?=
BUILD   ?= build
OPT     ?= -O2
FUZZ_SECONDS ?= 20

WARN    = -Wall -Wextra -Wpedantic -Wstrict-prototypes -Wmissing-prototypes -Wshadow -Werror
EXTRA   ?=
# The libraries are plain C11: src/runtime/file.c, the one file of theirs
# that calls POSIX, asks for it itself. The tool (getline), tests,
# benchmarks and the demo are programs around them and may use POSIX.
CORE_CFLAGS = -std=c11 $(OPT) -g $(WARN) $(EXTRA)
CFLAGS  = $(CORE_CFLAGS) -D_POSIX_C_SOURCE=200809L
LIBFLAGS = -fvisibility=hidden
DEPFLAGS = -MMD -MP
LDLIBS  += -lm

# Two sides (DESIGN.md): src/runtime/ is libbsphull, what a game links
# (header include/bsphull.h); src/compile/ is libbsphull_compile, the
# offline side (include/bsphull_compile.h), which may use the runtime.
# The include paths draw the line: a runtime file sees only include/ and
# src/runtime/, and BSP_RUNTIME_SOURCE makes bsphull_compile.h refuse it.
# src/tool/ is the bsphull tool, linked with both. Library objects are
# built with hidden visibility: libbsphull.so exports the BSP_API functions
# of bsphull.h and nothing else (tests/check_symbols.sh). The offline side
# calls runtime internals (allocation, errors, the flattener), so it is a
# static library, linked together with libbsphull.a.
RUNTIME_INC = -Iinclude -Isrc/runtime
COMPILE_INC = $(RUNTIME_INC) -Isrc/compile
RUNTIME_SRC = $(wildcard src/runtime/*.c)
COMPILE_SRC = $(wildcard src/compile/*.c)
LIB_SRC     = $(RUNTIME_SRC) $(COMPILE_SRC)
RUNTIME_OBJ = $(RUNTIME_SRC:src/%.c=$(BUILD)/obj/%.o)
COMPILE_OBJ = $(COMPILE_SRC:src/%.c=$(BUILD)/obj/%.o)
RUNTIME_PIC = $(RUNTIME_SRC:src/%.c=$(BUILD)/pic/%.o)
TEST_SRC = $(wildcard tests/test_*.c)
TEST_BIN = $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
TEST_SUPPORT = $(wildcard tests/support/*.c)
SUPPORT_OBJ = $(TEST_SUPPORT:tests/support/%.c=$(BUILD)/support/%.o)
BENCH_SRC = $(wildcard tests/bench/bench_*.c)
FUZZ_SRC = $(wildcard tests/fuzz/*.c)
TEST_INC = $(COMPILE_INC) -Itests/support

STATIC         = $(BUILD)/libbsphull.a
SHARED         = $(BUILD)/libbsphull.so
COMPILE_STATIC = $(BUILD)/libbsphull_compile.a
LIBS_STATIC    = $(COMPILE_STATIC) $(STATIC)
TOOL           = $(BUILD)/bsphull

.PHONY: all deps-pk3 test test-demo test-levels check check-scalar bench bench-splitters bench-chart bench-counts bench-deps fuzz soak coverage example demo install clean deps deps-demo

all: $(STATIC) $(SHARED) $(COMPILE_STATIC) $(TOOL)

# ---- Debian packages -------------------------------------------------------
# Installs what is missing when run as root with apt-get; otherwise prints
# the exact command.
define need_pkgs
	@missing=""; for p in $(1); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing:$$missing"; \
	    (apt-get install -y -q $$missing >/dev/null 2>&1 || \
	     (apt-get update -q >/dev/null 2>&1 && apt-get install -y -q $$missing >/dev/null)) || \
	    { echo "failed: apt-get install -y$$missing"; exit 1; }; \
	  else \
	    echo "missing Debian packages; run: sudo apt-get install -y$$missing"; exit 1; \
	  fi; \
	fi
endef

deps:
	$(call need_pkgs,libcmocka-dev pkg-config)

# libzip lets the tool read levels inside .pk3 archives; without it the
# tool is built all the same and says what to install when given one.
deps-pk3:
	$(call need_pkgs,libzip-dev pkg-config)

deps-demo:
	$(call need_pkgs,libosmesa6-dev libglfw3-dev libpng-dev pkg-config xvfb ffmpeg)

# ---- library and tool --------------------------------------------------------
$(BUILD)/obj/runtime/%.o: src/runtime/%.c
	@mkdir -p $(@D)
	$(CC) $(CORE_CFLAGS) $(LIBFLAGS) $(DEPFLAGS) $(RUNTIME_INC) -DBSP_RUNTIME_SOURCE -c $< -o $@

$(BUILD)/pic/runtime/%.o: src/runtime/%.c
	@mkdir -p $(@D)
	$(CC) $(CORE_CFLAGS) $(LIBFLAGS) $(DEPFLAGS) $(RUNTIME_INC) -DBSP_RUNTIME_SOURCE -fPIC -c $< -o $@

$(BUILD)/obj/compile/%.o: src/compile/%.c
	@mkdir -p $(@D)
	$(CC) $(CORE_CFLAGS) $(LIBFLAGS) $(DEPFLAGS) $(COMPILE_INC) -c $< -o $@

$(BUILD)/obj/tool/%.o: src/tool/%.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(ZIP_CFLAGS) $(DEPFLAGS) $(COMPILE_INC) -c $< -o $@

$(STATIC): $(RUNTIME_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(COMPILE_STATIC): $(COMPILE_OBJ)
	@rm -f $@
	ar rcs $@ $^

# --exclude-libs keeps what static archives bring in (libgcov's mangle_path
# and __gcov_* in the coverage build) out of the exported names.
$(SHARED): $(RUNTIME_PIC)
	$(CC) $(CORE_CFLAGS) -shared -Wl,-soname,libbsphull.so.0 -Wl,--exclude-libs,ALL -o $@ $^ $(LDLIBS)

# The tool alone links libzip (Quake 3 levels inside .pk3 archives), when
# libzip-dev is installed (make deps-pk3).
ifeq ($(shell pkg-config --exists libzip 2>/dev/null && echo yes),yes)
ZIP_CFLAGS = -DBSP_CLI_LIBZIP $(shell pkg-config --cflags libzip)
ZIP_LIBS   = $(shell pkg-config --libs libzip)
endif

$(TOOL): $(BUILD)/obj/tool/cli.o $(LIBS_STATIC)
	$(CC) $(CORE_CFLAGS) -o $@ $< $(LIBS_STATIC) $(ZIP_LIBS) $(LDLIBS)

# ---- tests -------------------------------------------------------------------
# Tests reach internals of both sides (tests/support/ too).
CMOCKA_LIBS = $(shell pkg-config --libs cmocka 2>/dev/null || echo -lcmocka)

$(BUILD)/support/%.o: tests/support/%.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(DEPFLAGS) $(TEST_INC) -c $< -o $@

$(BUILD)/tests/%.o: tests/%.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(DEPFLAGS) $(TEST_INC) -c $< -o $@

$(BUILD)/tests/%: $(BUILD)/tests/%.o $(SUPPORT_OBJ) $(LIBS_STATIC)
	$(CC) $(CFLAGS) -o $@ $< $(SUPPORT_OBJ) $(LIBS_STATIC) $(CMOCKA_LIBS) $(LDLIBS)

# tests/test_file_faults makes the operating system's calls fail under
# src/runtime/file.c: the linker sends them through the test's wrappers.
BSP_FILE_FAULT_WRAP = -Wl,--wrap=fstat,--wrap=open,--wrap=read,--wrap=write,--wrap=close,--wrap=fchmod,--wrap=fsync,--wrap=rename,--wrap=realpath
$(BUILD)/tests/test_file_faults: LDLIBS += $(BSP_FILE_FAULT_WRAP)

# Every test binary runs even when one fails; the target fails if any did.
# `make test` needs only cmocka and pkg-config: it runs the demo's tests
# too when the demo's libraries are there, and says so when they are not;
# `make test-demo` installs those and runs the demo's tests alone.
DEMO_FOUND = pkg-config --exists osmesa glfw3 gl libpng 2>/dev/null
define run_tests
	failed=0; for t in $(1); do \
	  echo "== $$t"; (cd tests && ../$$t) || failed=$$((failed+1)); \
	done
endef

test: deps
	@$(MAKE) --no-print-directory all $(TEST_BIN)
	@$(call run_tests,$(TEST_BIN)); \
	echo "== symbols"; tests/check_symbols.sh $(SHARED) include/bsphull.h || failed=$$((failed+1)); \
	if $(DEMO_FOUND); then \
	  $(MAKE) --no-print-directory test-demo || failed=$$((failed+1)); \
	else echo "skipping the demo's tests: no OSMesa/GLFW/libpng (make test-demo installs them)"; fi; \
	if [ $$failed -ne 0 ]; then echo "$$failed test program(s) failed"; exit 1; fi

test-demo: deps-demo
	@$(MAKE) --no-print-directory all $(DEMO_TEST_BIN)
	@$(call run_tests,$(DEMO_TEST_BIN)); \
	if [ $$failed -ne 0 ]; then echo "$$failed demo test program(s) failed"; exit 1; fi

check: deps
	@$(MAKE) --no-print-directory BUILD=build-san OPT=-O1 \
	  EXTRA="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer" test
	@$(MAKE) --no-print-directory check-scalar

# The query paths written twice, with SSE2 and without (entry_grid.h,
# trace.c): every x86-64 compiler defines __SSE2__, so the scalar ones are
# built here with the macro undefined (the compiler still emits SSE for
# float arithmetic, so results must be the same) and the tests that compare
# them with the walk from the root run on them.
SCALAR_TEST_BIN = $(addprefix build-scalar/tests/,test_trace test_trace_many test_entry_grid test_query)
check-scalar: deps
	@$(MAKE) --no-print-directory BUILD=build-scalar EXTRA="-U__SSE2__" $(SCALAR_TEST_BIN)
	@$(call run_tests,$(SCALAR_TEST_BIN)); \
	if [ $$failed -ne 0 ]; then echo "$$failed scalar-path test program(s) failed"; exit 1; fi

# ---- coverage ------------------------------------------------------------------
# The suite at -O0 with gcov instrumentation (build-cov/), then gcovr's
# line and branch counts of src/ (branches the compiler adds for itself,
# such as unreachable exception edges, left out). README names what stays
# uncovered and why.
GCOVR_FLAGS  = --root . --filter 'src/' --exclude-unreachable-branches --exclude-throw-branches
COV_TEST_BIN = $(TEST_SRC:tests/%.c=build-cov/tests/%)

coverage: deps
	$(call need_pkgs,gcovr)
	@rm -rf build-cov
	@$(MAKE) --no-print-directory BUILD=build-cov OPT=-O0 EXTRA="--coverage" all $(COV_TEST_BIN)
	@$(call run_tests,$(COV_TEST_BIN)); \
	if [ $$failed -ne 0 ]; then echo "$$failed test program(s) failed"; exit 1; fi
	gcovr $(GCOVR_FLAGS) --sort-percentage build-cov
	gcovr $(GCOVR_FLAGS) --branches --sort-percentage build-cov
	@gcovr $(GCOVR_FLAGS) --print-summary build-cov | tail -3

# ---- bench -------------------------------------------------------------------
# Each tests/bench/bench_*.c is a program printing name=value lines; they
# and the rival bench share the support code built at -O3.
BENCH_BIN     = $(BENCH_SRC:tests/bench/%.c=$(BUILD)/bench/%)
BENCH_CFLAGS  = $(CFLAGS) -O3 -march=native
BENCH_SUPPORT = $(TEST_SUPPORT:tests/support/%.c=$(BUILD)/bench/support/%.o)

$(BUILD)/bench/support/%.o: tests/support/%.c
	@mkdir -p $(@D)
	$(CC) $(BENCH_CFLAGS) $(DEPFLAGS) $(TEST_INC) -c $< -o $@

$(BUILD)/bench/%.o: tests/bench/%.c
	@mkdir -p $(@D)
	$(CC) $(BENCH_CFLAGS) $(DEPFLAGS) $(TEST_INC) -c $< -o $@

$(BUILD)/bench/%: $(BUILD)/bench/%.o $(BENCH_SUPPORT) $(LIBS_STATIC)
	$(CC) $(BENCH_CFLAGS) -o $@ $< $(BENCH_SUPPORT) $(LIBS_STATIC) $(LDLIBS)

# tests/bench/bench_anybox also sweeps OpenArena's oa_dm1 when
# openarena-data is installed and the tool reads .pk3 (make deps-pk3).
OA_PK3  = /usr/share/games/openarena/baseoa/pak1-maps.pk3
OA_BSPH = $(BUILD)/bench/oa_dm1.bsph

bench: all $(BENCH_BIN)
	@if [ -f $(OA_PK3) ]; then $(TOOL) compile $(OA_PK3):maps/oa_dm1.bsp -o $(OA_BSPH) > /dev/null 2>&1 \
	  || rm -f $(OA_BSPH); fi
	@oa=$$([ -f $(OA_BSPH) ] && echo ../$(OA_BSPH)); \
	for b in $(BENCH_BIN); do (cd tests && BSP_BENCH_OA=$$oa ../$$b) || exit 1; done
	@if $(MAKE) -s --no-print-directory bench-deps 2>/dev/null && command -v $(CXX) >/dev/null; then \
	  $(MAKE) --no-print-directory $(RIVAL_BIN) && (cd tests && ../$(RIVAL_BIN)); \
	else echo "skipping rival bench: install libembree-dev libbullet-dev"; fi

# The two splitters (bsp_compile_options.splitter) on the same benchmarks:
# bench_counts' side-by-side counts (counts_split_*), then bench_query,
# bench_trace and the rival bench once per splitter (BSP_SPLITTER=balance,
# sah), one right after the other, each line prefixed by the splitter.
SPLIT_BENCH = bench_query bench_trace

bench-splitters: all $(BENCH_BIN)
	@(cd tests && ../$(BUILD)/bench/bench_counts --splitters) || exit 1
	@rival=$$($(MAKE) -s --no-print-directory bench-deps 2>/dev/null && command -v $(CXX) >/dev/null \
	  && $(MAKE) -s --no-print-directory $(RIVAL_BIN) >/dev/null && echo rival); \
	for b in $(SPLIT_BENCH) $$rival; do for s in balance sah; do \
	  (cd tests && BSP_SPLITTER=$$s ../$(BUILD)/bench/$$b | sed "s/^/$${s}_/") || exit 1; \
	done; done

# The README's chart: one make bench run saved to BENCH_OUT (made when
# missing); per level and query kind the rates picked from its lines in
# millions per second ('-' where a peer has no such query): rays and box
# sweeps (rival), the world frame as objects inserted and paired per
# second (10,000 a frame), E1M1's point contents (bench_query); drawn by
# tests/bench/chart.gp (gnuplot).
BENCH_OUT ?= $(BUILD)/bench/bench.txt
CHART      = tests/bench/chart.png

bench-chart:
	@command -v gnuplot >/dev/null || { echo "make bench-chart needs gnuplot: apt-get install -y gnuplot-nox"; exit 1; }
	@[ -s $(BENCH_OUT) ] || { mkdir -p $(dir $(BENCH_OUT)) && $(MAKE) --no-print-directory bench > $(BENCH_OUT).tmp \
	  && mv $(BENCH_OUT).tmp $(BENCH_OUT); } || exit 1
	@awk -F'[= ]' '{ v[$$1] = $$2 } \
	  function g(k, s) { return (k in v) ? sprintf("%.4g", v[k] * s) : "-" } \
	  function fr(k) { return (k in v) ? sprintf("%.4g", 10 / v[k]) : "-" } \
	  END { \
	    print "e1m1_contents", g("e1m1_hull0_contents_iterative", 1), "-", "-", "-", "-"; \
	    split("e1m1 gen3000 terrain", V, " "); split("short long", L, " "); \
	    for (j = 1; j <= 3; j++) { lv = V[j]; \
	      for (i = 1; i <= 2; i++) { l = L[i]; \
	        print lv "_ray_" l, g(lv "_bsphull_" l "_lines_per_s", 1e-6), g(lv "_embree_" l "_rays_per_s", 1e-6), \
	          g(lv "_bullet_" l "_rays_per_s", 1e-6), g(lv "_quake_" l "_quake_lines_per_s", 1e-6), "-"; } \
	      for (i = 1; i <= 2; i++) { l = L[i]; \
	        print lv "_box_" l, g(lv "_bsphull_" l "_boxes_per_s", 1e-6), "-", g(lv "_bullet_" l "_sweeps_per_s", 1e-6), \
	          g(lv "_quake_" l "_quake_boxes_per_s", 1e-6), "-"; } \
	      p = lv "_world_n10000_"; \
	      print lv "_world", fr(p "bsp_world_frame"), "-", fr(p "dbvt_frame"), "-", fr(p "grid_frame"); } \
	  }' $(BENCH_OUT) > $(BUILD)/bench/chart.dat
	gnuplot -e "data='$(BUILD)/bench/chart.dat'; out='$(CHART)'" tests/bench/chart.gp
	@echo "wrote $(CHART) from $(BENCH_OUT)"

# Counts that do not move with the machine's load (HW counters are not
# available here): callgrind's cache and branch simulation over one query
# set per kind (tests/bench/bench_counts.c), collecting only the query
# loop; per query: instructions (Ir), L1 and last-level data read misses
# (D1mr, DLmr), mispredicted conditional branches (Bcm); point contents
# and short sweeps without and with the entry grid, long sweeps (which
# start at the root); per world frame (10,000 moving spheres inserted and
# paired, rival.cpp's scene) on E1M1, gen3000 and the rival terrain.
# Built like the library (-O2, no -march=native: valgrind does not decode
# every instruction of this machine, AVX-512 among them).
COUNTS_BIN = $(BUILD)/counts/bench_counts
COUNTS_EVENTS = Ir D1mr DLmr Bcm

$(COUNTS_BIN): tests/bench/bench_counts.c $(SUPPORT_OBJ) $(LIBS_STATIC)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(DEPFLAGS) $(TEST_INC) -o $@ $< $(SUPPORT_OBJ) $(LIBS_STATIC) $(LDLIBS)

bench-counts: all $(COUNTS_BIN)
	@command -v valgrind >/dev/null || { echo "make bench-counts needs valgrind"; exit 1; }
	@(cd tests && ../$(COUNTS_BIN) --save ../$(BUILD)/counts) || exit 1
	@for lv in e1m1 gen3000; do for k in contents short long; do \
	  gs="0 1"; [ $$k = long ] && gs=0; [ $$k = short ] && gs="0 2 1"; for g in $$gs; do \
	  out=$(BUILD)/counts/callgrind.$$lv.$$k.$$g; \
	  n=$$(cd tests && valgrind --tool=callgrind --cache-sim=yes --branch-sim=yes \
	    --toggle-collect='bench_counts_loop*' --callgrind-out-file=../$$out \
	    ../$(COUNTS_BIN) --loop $$k ../$(BUILD)/counts/$$lv.bsph $$g 2>/dev/null | sed -n 's/^queries=//p'); \
	  [ -n "$$n" ] || { echo "bench_counts --loop $$k $$lv failed"; exit 1; }; \
	  from=$$([ $$g = 1 ] && echo grid || ([ $$g = 2 ] && echo one_cell) || echo root); \
	  awk -v n=$$n -v pre="callgrind_$${lv}_point_$${k}_$$from" -v want="$(COUNTS_EVENTS)" \
	    '/^events:/ { for (i = 2; i <= NF; i++) ev[i - 1] = $$i } \
	     /^(summary|totals):/ { for (i = 2; i <= NF; i++) tot[ev[i - 1]] = $$i } \
	     END { c = split(want, w, " "); for (i = 1; i <= c; i++) printf "%s_%s=%.2f per query\n", pre, w[i], tot[w[i]] / n }' \
	    $$out || exit 1; \
	done; done; done
	@for lv in e1m1 gen3000 terrain; do \
	  out=$(BUILD)/counts/callgrind.$$lv.world; \
	  n=$$(cd tests && valgrind --tool=callgrind --cache-sim=yes --branch-sim=yes \
	    --toggle-collect='bench_counts_world_frames*' --callgrind-out-file=../$$out \
	    ../$(COUNTS_BIN) --world ../$(BUILD)/counts/$$lv.bsph 2>/dev/null | sed -n 's/^frames=//p'); \
	  [ -n "$$n" ] || { echo "bench_counts --world $$lv failed"; exit 1; }; \
	  awk -v n=$$n -v pre="callgrind_$${lv}_world_frame" -v want="$(COUNTS_EVENTS)" \
	    '/^events:/ { for (i = 2; i <= NF; i++) ev[i - 1] = $$i } \
	     /^(summary|totals):/ { for (i = 2; i <= NF; i++) tot[ev[i - 1]] = $$i } \
	     END { c = split(want, w, " "); for (i = 1; i <= c; i++) printf "%s_%s=%.0f per frame\n", pre, w[i], tot[w[i]] / n }' \
	    $$out || exit 1; \
	done

# tests/bench/rival.cpp (C++17, the only C++ program): Embree, Bullet and
# Quake's hull check on the levels and queries of bench_trace, and the
# world against a grid and Bullet's dbvt; needs libembree-dev,
# libbullet-dev. Quake's hull check is C (tests/bench/quake_hull.c), built
# like the benchmarks.
RIVAL_PKGS     = libembree-dev libbullet-dev pkg-config
RIVAL_BIN      = $(BUILD)/bench/rival
RIVAL_C_OBJ    = $(BUILD)/bench/quake_hull.o
RIVAL_CXXFLAGS = -std=c++17 -O3 -march=native -g -Wall -Wextra -Wpedantic -Wshadow -Werror \
                 -Iinclude -Itests/support -Itests/bench \
                 $(shell pkg-config --cflags bullet 2>/dev/null | sed 's/-I/-isystem /g')
RIVAL_LIBS     = -lembree3 -lBulletCollision -lLinearMath

bench-deps:
	$(call need_pkgs,$(RIVAL_PKGS))

$(RIVAL_BIN): tests/bench/rival.cpp $(RIVAL_C_OBJ) $(BENCH_SUPPORT) $(LIBS_STATIC)
	@mkdir -p $(@D)
	$(CXX) $(RIVAL_CXXFLAGS) $(DEPFLAGS) -o $@ $< $(RIVAL_C_OBJ) $(BENCH_SUPPORT) $(LIBS_STATIC) $(RIVAL_LIBS) $(LDLIBS)

# ---- fuzz --------------------------------------------------------------------
# Undefined behaviour stops a run (-fno-sanitize-recover) instead of being
# printed while the fuzzer goes on. The targets may use tests/support.
FUZZ_CFLAGS = -std=c11 -O1 -g $(COMPILE_INC) -Itests/support \
              -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
fuzz:
	@command -v clang >/dev/null || { echo "make fuzz needs clang: apt-get install -y clang"; exit 1; }
	@mkdir -p $(BUILD)/fuzz
	@for f in $(FUZZ_SRC); do \
	  n=$$(basename $$f .c); \
	  clang $(FUZZ_CFLAGS) -o $(BUILD)/fuzz/$$n $$f $(LIB_SRC) $(TEST_SUPPORT) -lm || exit 1; \
	  mkdir -p $(BUILD)/fuzz/$$n.corpus; \
	  seeds=tests/fuzz/seeds/$$n; [ -d $$seeds ] || seeds=; \
	  echo "== $$n ($(FUZZ_SECONDS) s)"; \
	  $(BUILD)/fuzz/$$n -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 \
	    $(BUILD)/fuzz/$$n.corpus $$seeds 2>&1 | grep -E 'stat::number_of_executed_units|ERROR|SUMMARY|Done' ; \
	  test $${PIPESTATUS[0]:-0} -eq 0 || exit 1; \
	done

# ---- soak --------------------------------------------------------------------
# Each tests/soak/soak_*.c is a program that runs a long property check,
# prints name=value lines (among them its violation counts) and exits
# non-zero on a violation. All run, from tests/; the target fails if any did.
SOAK_BIN = $(patsubst tests/soak/%.c,$(BUILD)/soak/%,$(wildcard tests/soak/soak_*.c))

$(BUILD)/soak/%.o: tests/soak/%.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(DEPFLAGS) $(TEST_INC) -c $< -o $@

$(BUILD)/soak/%: $(BUILD)/soak/%.o $(SUPPORT_OBJ) $(LIBS_STATIC)
	$(CC) $(CFLAGS) -o $@ $< $(SUPPORT_OBJ) $(LIBS_STATIC) $(LDLIBS)

soak: all $(SOAK_BIN)
	@failed=0; for s in $(SOAK_BIN); do \
	  echo "== $$s"; (cd tests && ../$$s) || failed=$$((failed+1)); \
	done; \
	if [ $$failed -ne 0 ]; then echo "$$failed soak program(s) failed"; exit 1; fi

# ---- test-levels --------------------------------------------------------------
# Every level of Debian's openarena-data (GPL), patches included: the .bsp
# files of its .pk3 archives, later archives replacing earlier ones as the
# game loads them, each compiled with the default hulls and checked in
# every hull against brute force over the same brushes and facets
# (tests/soak/levels_q3.c): LEVELS_POINTS points and LEVELS_SWEEPS sweeps
# per hull, one name=value line per level.
OA_DIR        ?= /usr/share/games/openarena/baseoa
LEVELS_POINTS ?= 2000
LEVELS_SWEEPS ?= 300

test-levels: all $(BUILD)/soak/levels_q3
	$(call need_pkgs,openarena-data unzip)
	@rm -rf $(BUILD)/levels && mkdir -p $(BUILD)/levels
	@for p in $(OA_DIR)/*.pk3; do \
	  unzip -qq -o -j $$p 'maps/*.bsp' -d $(BUILD)/levels 2>/dev/null || true; \
	done
	$(BUILD)/soak/levels_q3 $(LEVELS_POINTS) $(LEVELS_SWEEPS) $(BUILD)/levels/*.bsp

# ---- example -------------------------------------------------------------------
example: all
	$(TOOL) compile tests/data/room.map -o $(BUILD)/room.bsph
	$(TOOL) info $(BUILD)/room.bsph
	@echo "contents at 0 0 64 (point hull) and 0 0 -100 (below the floor):"
	@printf '0 0 64\n0 0 -100\n' | $(TOOL) contents $(BUILD)/room.bsph

# ---- demo --------------------------------------------------------------------
# The demo is built as a game is: it includes bsphull.h alone and links
# libbsphull alone, and its level is a .bsph (demo/level.map compiled by
# the tool with the point hull and the ball's box, embedded in the
# programs). demo/record.c, player.c and view.c are programs; the other
# demo/*.c are archived into libdemo.a. tests/demo/test_*.c are cmocka
# programs linked with the demo code, OSMesa and libpng (make test-demo).
DEMO_OUT      ?= demo/out
DEMO_MAIN      = demo/record.c demo/player.c demo/view.c
DEMO_SRC       = $(filter-out $(DEMO_MAIN),$(wildcard demo/*.c))
DEMO_OBJ       = $(DEMO_SRC:demo/%.c=$(BUILD)/demo/obj/%.o)
DEMO_AR        = $(BUILD)/demo/libdemo.a
DEMO_PROGS     = $(patsubst demo/%.c,$(BUILD)/demo/%,$(wildcard $(DEMO_MAIN)))
DEMO_TEST_BIN  = $(patsubst tests/%.c,$(BUILD)/tests/%,$(wildcard tests/demo/test_*.c))
DEMO_CFLAGS    = $(CFLAGS) $(DEPFLAGS) -Iinclude -Idemo -I$(BUILD)/demo
DEMO_BALL_HULL = -10,-10,-10:10,10,10
PNG_LIBS       = $(shell pkg-config --libs libpng 2>/dev/null || echo -lpng)
OSMESA_LIBS    = $(shell pkg-config --libs osmesa 2>/dev/null || echo -lOSMesa) $(PNG_LIBS)
GLFW_LIBS      = $(shell pkg-config --libs glfw3 gl 2>/dev/null || echo -lglfw -lGL) $(PNG_LIBS)
DEMO_TEST_LIBS = $(OSMESA_LIBS)

# The level's .bsph as a list of byte values for demo/level.c (od and sed
# are on every POSIX machine, xxd is not).
$(BUILD)/demo/level.bsph: demo/level.map $(TOOL)
	@mkdir -p $(@D)
	$(TOOL) compile $< -o $@ --hull $(DEMO_BALL_HULL) > /dev/null

$(BUILD)/demo/level_bsph.inc: $(BUILD)/demo/level.bsph
	od -An -v -tu1 $< | sed 's/[0-9][0-9]*/&,/g' > $@.tmp && mv $@.tmp $@

$(BUILD)/demo/obj/level.o: $(BUILD)/demo/level_bsph.inc

$(BUILD)/demo/obj/%.o: demo/%.c
	@mkdir -p $(@D)
	$(CC) $(DEMO_CFLAGS) -c $< -o $@

$(DEMO_AR): $(DEMO_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(BUILD)/demo/record: demo/record.c $(DEMO_AR) $(STATIC)
	$(CC) $(DEMO_CFLAGS) -o $@ $< $(DEMO_AR) $(STATIC) $(LDLIBS)

$(BUILD)/demo/player: demo/player.c $(DEMO_AR) $(STATIC)
	$(CC) $(DEMO_CFLAGS) -o $@ $< $(DEMO_AR) $(STATIC) $(OSMESA_LIBS) $(LDLIBS)

$(BUILD)/demo/view: demo/view.c $(DEMO_AR) $(STATIC)
	$(CC) $(DEMO_CFLAGS) -o $@ $< $(DEMO_AR) $(STATIC) $(GLFW_LIBS) $(LDLIBS)

$(BUILD)/tests/demo/%.o: tests/demo/%.c
	@mkdir -p $(@D)
	$(CC) $(DEMO_CFLAGS) -Itests/support -DDEMO_BIN='"../$(BUILD)/demo"' -c $< -o $@

$(BUILD)/tests/demo/%: $(BUILD)/tests/demo/%.o $(SUPPORT_OBJ) $(DEMO_AR) $(LIBS_STATIC)
	$(CC) $(CFLAGS) -o $@ $< $(SUPPORT_OBJ) $(DEMO_AR) $(LIBS_STATIC) $(CMOCKA_LIBS) \
	  $(DEMO_TEST_LIBS) $(LDLIBS)

# The viewer test starts the viewer program under Xvfb, the player test
# the player (and ffmpeg, ffprobe when they are installed).
$(BUILD)/tests/demo/test_view: $(BUILD)/demo/view
$(BUILD)/tests/demo/test_player: $(BUILD)/demo/player $(BUILD)/demo/e1m1.bsph

# demo/out/demo.mp4 (1280x720, 60 fps, H.264): the scripted walk on E1M1,
# compiled here from tests/data/e1m1.map with the point hull, Quake's
# player hull and the thrown balls' box, then 4 s at a sloped edge against
# the hull without edge bevels (24 s in all); demo/out/balls/demo.mp4: the arena's 64
# balls. Each with its contact_sheet.png; DEMO_FLAGS=--png adds the PNG
# frames.
DEMO_FLAGS ?=
$(BUILD)/demo/e1m1.bsph: tests/data/e1m1.map $(TOOL)
	@mkdir -p $(@D)
	$(TOOL) compile $< -o $@ --hull -16,-16,-24:16,16,32 --hull -6,-6,-6:6,6,6 > /dev/null

# The same level's player hull without edge bevels, for the comparison at
# a sloped edge at the end of the video.
$(BUILD)/demo/e1m1_axial.bsph: tests/data/e1m1.map $(TOOL)
	@mkdir -p $(@D)
	$(TOOL) compile $< -o $@ --hull -16,-16,-24:16,16,32 --axial-bevels-only --no-faces --no-entities > /dev/null

demo: deps-demo
	@$(MAKE) --no-print-directory all $(DEMO_PROGS) $(BUILD)/demo/e1m1.bsph $(BUILD)/demo/e1m1_axial.bsph
	@mkdir -p $(DEMO_OUT)/balls
	$(BUILD)/demo/player --tour --level $(BUILD)/demo/e1m1.bsph --compare $(BUILD)/demo/e1m1_axial.bsph \
	  -o $(DEMO_OUT) $(DEMO_FLAGS)
	$(BUILD)/demo/record -o $(DEMO_OUT)/balls/demo.bsplay
	$(BUILD)/demo/player $(DEMO_OUT)/balls/demo.bsplay -o $(DEMO_OUT)/balls $(DEMO_FLAGS)

# ---- install -------------------------------------------------------------------
install: all
	install -d $(DESTDIR)$(PREFIX)/include $(DESTDIR)$(PREFIX)/lib/pkgconfig $(DESTDIR)$(PREFIX)/bin
	install -m 644 include/bsphull.h include/bsphull_compile.h $(DESTDIR)$(PREFIX)/include/
	install -m 644 $(STATIC) $(COMPILE_STATIC) $(DESTDIR)$(PREFIX)/lib/
	install -m 755 $(SHARED) $(DESTDIR)$(PREFIX)/lib/libbsphull.so.0
	ln -sf libbsphull.so.0 $(DESTDIR)$(PREFIX)/lib/libbsphull.so
	install -m 755 $(TOOL) $(DESTDIR)$(PREFIX)/bin/
	printf 'prefix=%s\nlibdir=$${prefix}/lib\nincludedir=$${prefix}/include\n\nName: bsphull\nDescription: collision against compiled BSP hulls (runtime)\nVersion: 0.1.0\nLibs: -L$${libdir} -lbsphull\nLibs.private: -lm\nCflags: -I$${includedir}\n' \
	  '$(PREFIX)' > $(DESTDIR)$(PREFIX)/lib/pkgconfig/bsphull.pc
	printf 'prefix=%s\nlibdir=$${prefix}/lib\nincludedir=$${prefix}/include\n\nName: bsphull_compile\nDescription: compiles levels into bsphull models (offline side)\nVersion: 0.1.0\nLibs: $${libdir}/libbsphull_compile.a $${libdir}/libbsphull.a -lm\nCflags: -I$${includedir}\n' \
	  '$(PREFIX)' > $(DESTDIR)$(PREFIX)/lib/pkgconfig/bsphull_compile.pc

clean:
	rm -rf build build-san build-cov build-scalar demo/out

# Header dependencies written by -MMD.
-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
