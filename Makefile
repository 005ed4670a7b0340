# bsphull — build, test, sanitize, bench, fuzz, install.
#
#   make            static + shared library and the bsphull tool (build/)
#   make test       the cmocka suite
#   make check      the suite under ASan + UBSan (build-san/)
#   make bench      benchmarks, name=value lines (with Embree and Bullet when present)
#   make bench-deps libembree-dev and libbullet-dev for the rival bench
#   make fuzz       libFuzzer targets, bounded time (FUZZ_SECONDS each)
#   make soak       long brute-force comparisons on more seeds (SOAK_SEEDS)
#   make example    compile the bundled sample level and query it
#   make demo       record a simulation and render it offscreen
#   make install    PREFIX=/usr/local DESTDIR= : header, libs, tool, bsphull.pc

SHELL   := /bin/bash
CC      ?= cc
PREFIX  ?= /usr/local
DESTDIR ?=
BUILD   ?= build
OPT     ?= -O2
FUZZ_SECONDS ?= 20

WARN    = -Wall -Wextra -Wpedantic -Wstrict-prototypes -Wmissing-prototypes -Wshadow -Werror
EXTRA   ?=
CFLAGS  = -std=c11 $(OPT) -g $(WARN) -D_POSIX_C_SOURCE=200809L -Iinclude -Isrc $(EXTRA)
LDLIBS  += -lm

LIB_SRC  = $(filter-out src/cli.c,$(wildcard src/*.c))
LIB_OBJ  = $(LIB_SRC:src/%.c=$(BUILD)/obj/%.o)
PIC_OBJ  = $(LIB_SRC:src/%.c=$(BUILD)/pic/%.o)
TEST_SRC = $(wildcard tests/test_*.c)
TEST_BIN = $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
TEST_SUPPORT = $(wildcard tests/support/*.c)
BENCH_SRC = $(wildcard tests/bench/bench_*.c)
FUZZ_SRC = $(wildcard tests/fuzz/*.c)

STATIC = $(BUILD)/libbsphull.a
SHARED = $(BUILD)/libbsphull.so
TOOL   = $(BUILD)/bsphull

.PHONY: all test check bench bench-deps fuzz soak example demo install clean deps deps-demo

all: $(STATIC) $(SHARED) $(TOOL)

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

deps-demo:
	$(call need_pkgs,libosmesa6-dev libglfw3-dev libpng-dev pkg-config xvfb)

# ---- library and tool --------------------------------------------------------
$(BUILD)/obj/%.o: src/%.c $(wildcard src/*.h) include/bsphull.h
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -c $< -o $@

$(BUILD)/pic/%.o: src/%.c $(wildcard src/*.h) include/bsphull.h
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -fPIC -c $< -o $@

$(STATIC): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(SHARED): $(PIC_OBJ)
	$(CC) $(CFLAGS) -shared -Wl,-soname,libbsphull.so.0 -o $@ $^ $(LDLIBS)

$(TOOL): src/cli.c $(STATIC)
	$(CC) $(CFLAGS) -o $@ $< $(STATIC) $(LDLIBS)

# ---- tests -------------------------------------------------------------------
CMOCKA_LIBS = $(shell pkg-config --libs cmocka 2>/dev/null || echo -lcmocka)

$(BUILD)/tests/%: tests/%.c $(TEST_SUPPORT) $(wildcard tests/support/*.h) $(STATIC)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -Itests/support -o $@ $< $(TEST_SUPPORT) $(STATIC) $(CMOCKA_LIBS) $(LDLIBS)

# Every test binary runs even when one fails; the target fails if any did.
test: deps deps-demo
	@$(MAKE) --no-print-directory all $(TEST_BIN)
	@failed=0; for t in $(TEST_BIN); do \
	  echo "== $$t"; (cd tests && ../$$t) || failed=$$((failed+1)); \
	done; \
	if [ $$failed -ne 0 ]; then echo "$$failed test program(s) failed"; exit 1; fi

check: deps
	@$(MAKE) --no-print-directory BUILD=build-san OPT=-O1 \
	  EXTRA="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer" test

# ---- bench -------------------------------------------------------------------
# Each tests/bench/bench_*.c is a program printing name=value lines.
BENCH_BIN = $(BENCH_SRC:tests/bench/%.c=$(BUILD)/bench/%)

$(BUILD)/bench/%: tests/bench/%.c $(TEST_SUPPORT) $(wildcard tests/support/*.h) $(STATIC)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -O3 -march=native -Itests/support -o $@ $< $(TEST_SUPPORT) $(STATIC) $(LDLIBS)

bench: all $(BENCH_BIN)
	@for b in $(BENCH_BIN); do (cd tests && ../$$b) || exit 1; done
	@if $(MAKE) -s --no-print-directory bench-deps 2>/dev/null && command -v $(CXX) >/dev/null; then \
	  $(MAKE) --no-print-directory $(RIVAL_BIN) && (cd tests && ../$(RIVAL_BIN)); \
	else echo "skipping rival bench: install libembree-dev libbullet-dev"; fi

# tests/bench/rival.cpp (C++17, the only C++ program): Embree and Bullet on
# the level and queries of bench_trace; needs libembree-dev, libbullet-dev.
RIVAL_PKGS     = libembree-dev libbullet-dev pkg-config
RIVAL_BIN      = $(BUILD)/bench/rival
RIVAL_OBJ      = $(TEST_SUPPORT:tests/support/%.c=$(BUILD)/rival/%.o)
RIVAL_CXXFLAGS = -std=c++17 -O3 -march=native -g -Wall -Wextra -Wpedantic -Wshadow -Werror \
                 -Iinclude -Itests/support \
                 $(shell pkg-config --cflags bullet 2>/dev/null | sed 's/-I/-isystem /g')
RIVAL_LIBS     = -lembree3 -lBulletCollision -lLinearMath

bench-deps:
	$(call need_pkgs,$(RIVAL_PKGS))

$(BUILD)/rival/%.o: tests/support/%.c $(wildcard tests/support/*.h)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -O3 -march=native -Itests/support -c $< -o $@

$(RIVAL_BIN): tests/bench/rival.cpp $(RIVAL_OBJ) $(wildcard tests/support/*.h) include/bsphull.h $(STATIC)
	@mkdir -p $(@D)
	$(CXX) $(RIVAL_CXXFLAGS) -o $@ $< $(RIVAL_OBJ) $(STATIC) $(RIVAL_LIBS) $(LDLIBS)

# ---- soak --------------------------------------------------------------------
# Each section runs one program of tests/soak/; they print name=value lines.
SOAK_SEEDS ?= 40

# Terrain and random levels against brute force in every hull (the checks
# of tests/test_fidelity.c on SOAK_SEEDS seeds of each).
$(BUILD)/soak/soak_fidelity: tests/soak/soak_fidelity.c $(TEST_SUPPORT) $(wildcard tests/support/*.h) $(STATIC)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -Itests/support -o $@ $< $(TEST_SUPPORT) $(STATIC) $(LDLIBS)

soak: all $(BUILD)/soak/soak_fidelity
	$(BUILD)/soak/soak_fidelity $(SOAK_SEEDS)

# ---- fuzz --------------------------------------------------------------------
FUZZ_CFLAGS = -std=c11 -O1 -g -D_POSIX_C_SOURCE=200809L -Iinclude -Isrc \
              -fsanitize=fuzzer,address,undefined
fuzz:
	@command -v clang >/dev/null || { echo "make fuzz needs clang: apt-get install -y clang"; exit 1; }
	@mkdir -p $(BUILD)/fuzz
	@for f in $(FUZZ_SRC); do \
	  n=$$(basename $$f .c); \
	  clang $(FUZZ_CFLAGS) -o $(BUILD)/fuzz/$$n $$f $(LIB_SRC) -lm || exit 1; \
	  mkdir -p $(BUILD)/fuzz/$$n.corpus; \
	  seeds=tests/fuzz/seeds/$$n; [ -d $$seeds ] || seeds=; \
	  echo "== $$n ($(FUZZ_SECONDS) s)"; \
	  $(BUILD)/fuzz/$$n -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 \
	    $(BUILD)/fuzz/$$n.corpus $$seeds 2>&1 | grep -E 'stat::number_of_executed_units|ERROR|SUMMARY|Done' ; \
	  test $${PIPESTATUS[0]:-0} -eq 0 || exit 1; \
	done

# ---- example -------------------------------------------------------------------
example: all
	$(TOOL) compile tests/data/room.map -o $(BUILD)/room.bsph
	$(TOOL) info $(BUILD)/room.bsph
	@echo "contents at 0 0 64 (point hull) and 0 0 -100 (below the floor):"
	@printf '0 0 64\n0 0 -100\n' | $(TOOL) contents $(BUILD)/room.bsph

# ---- demo --------------------------------------------------------------------
# demo/record.c, player.c and view.c are programs; the other demo/*.c are
# archived into libdemo.a. tests/demo/test_*.c are cmocka programs run by
# `make test` like the others, linked with the demo code, OSMesa and libpng.
DEMO_OUT      ?= demo/out
DEMO_MAIN      = demo/record.c demo/player.c demo/view.c
DEMO_SRC       = $(filter-out $(DEMO_MAIN),$(wildcard demo/*.c))
DEMO_OBJ       = $(DEMO_SRC:demo/%.c=$(BUILD)/demo/obj/%.o)
DEMO_AR        = $(BUILD)/demo/libdemo.a
DEMO_PROGS     = $(patsubst demo/%.c,$(BUILD)/demo/%,$(wildcard $(DEMO_MAIN)))
DEMO_TEST_BIN  = $(patsubst tests/%.c,$(BUILD)/tests/%,$(wildcard tests/demo/test_*.c))
DEMO_CFLAGS    = $(CFLAGS) -Idemo -I$(BUILD)/demo
PNG_LIBS       = $(shell pkg-config --libs libpng 2>/dev/null || echo -lpng)
OSMESA_LIBS    = $(shell pkg-config --libs osmesa 2>/dev/null || echo -lOSMesa) $(PNG_LIBS)
GLFW_LIBS      = $(shell pkg-config --libs glfw3 gl 2>/dev/null || echo -lglfw -lGL) $(PNG_LIBS)
DEMO_TEST_LIBS = $(OSMESA_LIBS)
TEST_BIN      += $(DEMO_TEST_BIN)

# The level's text as a list of byte values for demo/level.c (od and sed
# are on every POSIX machine, xxd is not).
$(BUILD)/demo/level_map.inc: demo/level.map
	@mkdir -p $(@D)
	od -An -v -tu1 $< | sed 's/[0-9][0-9]*/&,/g' > $@.tmp && mv $@.tmp $@

$(BUILD)/demo/obj/level.o: $(BUILD)/demo/level_map.inc

$(BUILD)/demo/obj/%.o: demo/%.c $(wildcard demo/*.h) $(wildcard src/*.h) include/bsphull.h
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

$(BUILD)/tests/demo/%: tests/demo/%.c $(TEST_SUPPORT) $(wildcard tests/support/*.h) $(DEMO_AR) $(STATIC)
	@mkdir -p $(@D)
	$(CC) $(DEMO_CFLAGS) -Itests/support -DBSP_DEMO_BIN='"../$(BUILD)/demo"' -o $@ $< \
	  $(TEST_SUPPORT) $(DEMO_AR) $(STATIC) $(CMOCKA_LIBS) $(DEMO_TEST_LIBS) $(LDLIBS)

# The viewer test starts the viewer program under Xvfb.
$(BUILD)/tests/demo/test_view: $(BUILD)/demo/view

demo: deps-demo
	@$(MAKE) --no-print-directory all $(DEMO_PROGS)
	@mkdir -p $(DEMO_OUT)
	$(BUILD)/demo/record -o $(DEMO_OUT)/demo.bsplay
	$(BUILD)/demo/player $(DEMO_OUT)/demo.bsplay -o $(DEMO_OUT)

# ---- install -------------------------------------------------------------------
install: all
	install -d $(DESTDIR)$(PREFIX)/include $(DESTDIR)$(PREFIX)/lib/pkgconfig $(DESTDIR)$(PREFIX)/bin
	install -m 644 include/bsphull.h $(DESTDIR)$(PREFIX)/include/
	install -m 644 $(STATIC) $(DESTDIR)$(PREFIX)/lib/
	install -m 755 $(SHARED) $(DESTDIR)$(PREFIX)/lib/libbsphull.so.0
	ln -sf libbsphull.so.0 $(DESTDIR)$(PREFIX)/lib/libbsphull.so
	install -m 755 $(TOOL) $(DESTDIR)$(PREFIX)/bin/
	printf 'prefix=%s\nlibdir=$${prefix}/lib\nincludedir=$${prefix}/include\n\nName: bsphull\nDescription: collision against compiled BSP hulls\nVersion: 0.1.0\nLibs: -L$${libdir} -lbsphull\nLibs.private: -lm\nCflags: -I$${includedir}\n' \
	  '$(PREFIX)' > $(DESTDIR)$(PREFIX)/lib/pkgconfig/bsphull.pc

clean:
	rm -rf build build-san demo/out
