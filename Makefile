# armsil — one non-recursive Makefile for the whole tree.
#
#   make run      set up (packages, LCM route), build, run the main job
#   make test     build and run every test (unit first, then in-the-loop)
#   make bench    build and run the benchmarks (figures in docs/benchmarks.md)
#   make all      build everything;  make clean  remove build/
#
# Everything is built out of tree into $(B)/.  Sources are found by directory,
# so adding a file never needs an edit here:
#   firmware/src/*.c            -> $(B)/lib/libarmfw.a   (the firmware core)
#   firmware/host/NAME.c        -> $(B)/bin/NAME         (host-side demos)
#   lcm_types/*.lcm             -> C, C++, Python bindings in $(B)/gen/lcm
#   host_sim/src/*.cpp          -> $(B)/lib/libarmsim.a  (plant, planner, ...)
#   host_sim/src/ndplan/*.cpp   -> $(B)/lib/libarmsim.a  (the n-D planner, Qhull + GLPK)
#   host_sim/apps/NAME.cpp      -> $(B)/bin/NAME
#   tools/apps/NAME.cpp         -> $(B)/bin/NAME
#   tools/bench/NAME.{c,cpp}    -> $(B)/bench/NAME       (run by `make bench`)
#   tests/DIR/test_NAME.{c,cpp} -> $(B)/tests/DIR/test_NAME
# Local overrides (compiler, flags) go in an optional config.mk.

.DEFAULT_GOAL := all
# Keep intermediate objects (pattern-rule chains would otherwise delete them).
.SECONDARY:
MAKEFLAGS += -j$(shell nproc 2>/dev/null || echo 2)
B := build

-include config.mk

# ---- dependencies --------------------------------------------------------
# tools/install-deps.sh installs missing Debian/pip packages and writes the
# flags it found to $(B)/deps.mk; make rebuilds that file first and restarts.
ifeq ($(filter clean,$(MAKECMDGOALS)),)
-include $(B)/deps.mk
endif
$(B)/deps.mk: tools/install-deps.sh
	@tools/install-deps.sh $@

# ---- flags ---------------------------------------------------------------
WARN      := -Wall -Wextra -Werror
OPT       ?= -O2 -g
DEPFLAGS   = -MMD -MP
SYS_EIGEN  = $(patsubst -I%,-isystem %,$(EIGEN_CFLAGS))
SYS_LCM    = $(patsubst -I%,-isystem %,$(LCM_CFLAGS))

# The firmware core: strict C11, and no floating point at all.  On x86-64
# -mgeneral-regs-only makes any float/double operation a compile error, so the
# build itself proves the control path is integer-only.  fw-purity (below)
# additionally checks the library links nothing but a tiny libc allowlist.
FW_CFLAGS  := -std=c11 $(OPT) $(WARN) -Wpedantic -Wshadow -Wstrict-prototypes \
              -Wmissing-prototypes -Wdouble-promotion -Wvla -fno-common \
              -mgeneral-regs-only -Ifirmware/include
# Host C (demos, firmware SIL adapter, C tests): floating point allowed.
HOST_CFLAGS = -std=c11 $(OPT) $(WARN) -Ifirmware/include -Itests -I$(B)/gen/lcm/c $(SYS_LCM)
CXXFLAGS_ARM = -std=c++17 $(OPT) $(WARN) -Ihost_sim/include -Ifirmware/include -Ifirmware/sil -Itests \
               -I$(B)/gen/lcm/cpp -I$(B)/gen/lcm/c $(SYS_EIGEN) $(SYS_LCM) -pthread
# Qhull (reentrant) and GLPK serve only the n-D planner (host_sim/src/ndplan);
# --as-needed keeps them out of the programs that do not call it.
LDLIBS_ARM   = $(LCM_LIBS) -Wl,--as-needed -lqhull_r -lglpk -Wl,--no-as-needed -lm -pthread

# ---- LCM bindings (generated, never committed) ---------------------------
LCM_DEFS   := $(wildcard lcm_types/*.lcm)
LCM_STAMP  := $(B)/gen/lcm/.stamp
LCM_C_SRC  := $(patsubst lcm_types/%.lcm,$(B)/gen/lcm/c/armsil_%.c,$(LCM_DEFS))
LCM_C_OBJ  := $(patsubst %.c,%.o,$(LCM_C_SRC))
LCM_LIB    := $(B)/lib/libarmsil_lcm.a

$(LCM_STAMP): $(LCM_DEFS) | $(B)/deps.mk
	@rm -rf $(B)/gen/lcm && mkdir -p $(B)/gen/lcm/c $(B)/gen/lcm/cpp $(B)/gen/lcm/python
	lcm-gen -c --c-cpath $(B)/gen/lcm/c --c-hpath $(B)/gen/lcm/c $(LCM_DEFS)
	lcm-gen -x --cpp-hpath $(B)/gen/lcm/cpp $(LCM_DEFS)
	lcm-gen -p --ppath $(B)/gen/lcm/python $(LCM_DEFS)
	@touch $@
$(LCM_C_SRC): $(LCM_STAMP)
$(LCM_C_OBJ): %.o: %.c
	$(CC) -std=c11 $(OPT) -Wall -I$(B)/gen/lcm/c $(SYS_LCM) -c $< -o $@
$(LCM_LIB): $(LCM_C_OBJ)
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

# ---- firmware core -------------------------------------------------------
FW_SRC  := $(wildcard firmware/src/*.c)
FW_OBJ  := $(patsubst %.c,$(B)/obj/%.o,$(FW_SRC))
FW_LIB  := $(B)/lib/libarmfw.a

$(B)/obj/firmware/src/%.o: firmware/src/%.c | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(FW_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(FW_LIB): $(FW_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

.PHONY: fw-purity
fw-purity: $(FW_LIB)
	@tools/fw-purity.sh $(FW_LIB)

FW_HOST_SRC := $(wildcard firmware/host/*.c)
FW_HOST_BIN := $(patsubst firmware/host/%.c,$(B)/bin/%,$(FW_HOST_SRC))
$(B)/obj/firmware/host/%.o: firmware/host/%.c | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(B)/bin/%: $(B)/obj/firmware/host/%.o $(FW_LIB)
	@mkdir -p $(@D)
	$(CC) $^ -lm -o $@

# ---- firmware SIL adapter (C, LCM transport) -----------------------------
FW_SIL_SRC := $(wildcard firmware/sil/*.c)
FW_SIL_OBJ := $(patsubst %.c,$(B)/obj/%.o,$(FW_SIL_SRC))
$(B)/obj/firmware/sil/%.o: firmware/sil/%.c $(LCM_STAMP) | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) $(DEPFLAGS) -c $< -o $@
# Everything but main_lcm.c is also archived for in-process use by libarmsim
# (the single-process SIL mode runs exactly these objects).
FW_SIL_LIB := $(B)/lib/libarmfw_sil.a
$(FW_SIL_LIB): $(filter-out %/main_lcm.o,$(FW_SIL_OBJ))
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^
ifneq ($(FW_SIL_SRC),)
$(B)/bin/arm_firmware: $(FW_SIL_OBJ) $(FW_LIB) $(LCM_LIB)
	@mkdir -p $(@D)
	$(CC) $^ $(LCM_LIBS) -lm -o $@
endif

# ---- host simulation library and apps (C++17, Eigen) ---------------------
SIM_SRC := $(wildcard host_sim/src/*.cpp host_sim/src/ndplan/*.cpp)
SIM_OBJ := $(patsubst %.cpp,$(B)/obj/%.o,$(SIM_SRC))
SIM_LIB := $(B)/lib/libarmsim.a

$(B)/obj/%.o: %.cpp $(LCM_STAMP) | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_ARM) $(DEPFLAGS) -c $< -o $@
$(SIM_LIB): $(SIM_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

APP_SRC := $(wildcard host_sim/apps/*.cpp tools/apps/*.cpp)
APP_BIN := $(foreach s,$(APP_SRC),$(B)/bin/$(basename $(notdir $(s))))
HOST_LIBS := $(SIM_LIB) $(if $(FW_SIL_SRC),$(FW_SIL_LIB)) $(FW_LIB) $(LCM_LIB)
define app_rule
$(B)/bin/$(basename $(notdir $(1))): $(patsubst %.cpp,$(B)/obj/%.o,$(1)) $(HOST_LIBS)
	@mkdir -p $$(@D)
	$$(CXX) $$^ $$(LDLIBS_ARM) -o $$@
endef
$(foreach s,$(APP_SRC),$(eval $(call app_rule,$(s))))
# The renderer is the only program that needs OSMesa (never add -lGL: it
# breaks OSMesa's software context) and libpng.
$(B)/bin/arm_render: LDLIBS_ARM += $(OSMESA_LIBS) $(PNG_LIBS)

# Scripts (Python tools) are installed next to the binaries.
SCRIPT_SRC := $(wildcard tools/bin/*)
SCRIPT_BIN := $(patsubst tools/bin/%,$(B)/bin/%,$(SCRIPT_SRC))
$(B)/bin/%: tools/bin/%
	@mkdir -p $(@D)
	cp $< $@ && chmod +x $@

# ---- benchmarks ----------------------------------------------------------
BENCH_SRC := $(wildcard tools/bench/*.c tools/bench/*.cpp)
BENCH_BIN := $(foreach s,$(BENCH_SRC),$(B)/bench/$(basename $(notdir $(s))))
$(B)/obj/tools/bench/%.o: tools/bench/%.c | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) $(DEPFLAGS) -c $< -o $@
define bench_rule
$(B)/bench/$(basename $(notdir $(1))): $(patsubst %,$(B)/obj/%.o,$(basename $(1))) $(HOST_LIBS)
	@mkdir -p $$(@D)
	$$(CXX) $$^ $$(LDLIBS_ARM) -o $$@
endef
$(foreach s,$(BENCH_SRC),$(eval $(call bench_rule,$(s))))

# ---- tests (CMocka, C and C++) -------------------------------------------
TEST_C_SRC   := $(wildcard tests/*/test_*.c)
TEST_CXX_SRC := $(wildcard tests/*/test_*.cpp)
TEST_BIN := $(patsubst tests/%.c,$(B)/tests/%,$(TEST_C_SRC)) \
            $(patsubst tests/%.cpp,$(B)/tests/%,$(TEST_CXX_SRC))
$(B)/obj/tests/%.o: tests/%.c $(LCM_STAMP) | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) $(DEPFLAGS) -c $< -o $@
define test_rule
$(B)/tests/$(basename $(1:tests/%=%)): $(patsubst %,$(B)/obj/%.o,$(basename $(1))) $(HOST_LIBS)
	@mkdir -p $$(@D)
	$$(CXX) $$^ $$(CMOCKA_LIBS) $$(LDLIBS_ARM) -o $$@
endef
$(foreach s,$(TEST_C_SRC) $(TEST_CXX_SRC),$(eval $(call test_rule,$(s))))

# ---- header check: every public header compiles on its own ---------------
FW_HDRS  := $(wildcard firmware/include/armfw/*.h)
SIM_HDRS := $(wildcard host_sim/include/armsim/*.hpp host_sim/include/armsim/ndplan/*.hpp)
HDR_OK   := $(patsubst %,$(B)/hdr-check/%.ok,$(FW_HDRS) $(SIM_HDRS))
$(B)/hdr-check/%.h.ok: %.h | $(B)/deps.mk
	@mkdir -p $(@D)
	printf '#include "%s"\ntypedef int hdr_check_nonempty;\n' $(abspath $<) | $(CC) $(FW_CFLAGS) -fsyntax-only -x c -
	@touch $@
$(B)/hdr-check/%.hpp.ok: %.hpp $(LCM_STAMP) | $(B)/deps.mk
	@mkdir -p $(@D)
	printf '#include "%s"\n' $(abspath $<) | $(CXX) $(CXXFLAGS_ARM) -fsyntax-only -x c++ -
	@touch $@
.PHONY: hdr-check
hdr-check: $(HDR_OK)

# ---- top-level targets ---------------------------------------------------
ALL_BIN := $(FW_HOST_BIN) $(APP_BIN) $(SCRIPT_BIN) $(if $(FW_SIL_SRC),$(B)/bin/arm_firmware)
.PHONY: all test bench run run-all clean lcm lcm-route
all: $(FW_LIB) $(SIM_LIB) $(LCM_LIB) $(ALL_BIN) $(TEST_BIN) $(BENCH_BIN) fw-purity hdr-check
lcm: $(LCM_STAMP)

lcm-route:
	@tools/lcm-route.sh

test: all lcm-route
	@tools/run-tests.sh $(B) $(sort $(TEST_BIN))

bench: all
	@tools/bench/run.sh $(B)

SCENARIO ?=
run: all lcm-route
	@tools/run-main.sh $(B) $(SCENARIO)

# ---- gain schedule (issue 6): re-tune from scratch, install the table -------
# TUNE_FLAGS=--resume continues an interrupted run from its checkpoint.
TUNE_FLAGS ?=
.PHONY: tune
tune: $(B)/bin/arm_tune $(B)/bin/arm_plot_gains
	$(B)/bin/arm_tune --tau 0.25 --horizon 3 --out $(B)/gen/gain_table_tuned.c --install \
	  --stats docs/data/gain_table_tuned.stats.json $(TUNE_FLAGS)
	$(B)/bin/arm_plot_gains docs/data/gain_table_tuned.json docs/img

# ---- the Appendix-B experiment (issue 15): n-D planner, 2..9 D, 10 runs each
# Writes docs/data/bench_nd.json and the figure docs/img/bench_nd.png.
BENCH_ND_FLAGS ?= --runs 10
.PHONY: bench-nd
bench-nd: $(B)/bench/bench_nd
	$(B)/bench/bench_nd $(BENCH_ND_FLAGS) --json docs/data/bench_nd.json
	python3 tools/bench/plot_nd.py docs/data/bench_nd.json docs/img/bench_nd.png

run-all: all lcm-route
	@tools/run-all.sh $(B)

clean:
	rm -rf $(B)

include firmware/targets/target.mk

-include $(shell find $(B)/obj -name '*.d' 2>/dev/null)
