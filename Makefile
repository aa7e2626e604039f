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
#   firmware/app/*.c            -> $(B)/lib/libarmfw_app.a   (fw_node: in-the-loop rules)
#   firmware/proto/*.c          -> $(B)/lib/libarmproto.a    (serial link: frames, messages, pil_link)
#   firmware/hal/lcm/*.c        -> $(B)/lib/libarmfw_hal_lcm.a + $(B)/bin/arm_firmware (LCM HAL)
#   firmware/targets/           -> the Cortex-M image (firmware/targets/target.mk)
#   docs/data/gain_table_tuned.json -> $(B)/gen/firmware/gain_table_tuned.c (into libarmfw)
#   firmware/host/NAME.c        -> $(B)/bin/NAME         (host-side demos)
#   lcm_types/*.lcm             -> C, C++, Python bindings in $(B)/gen/lcm
#   host_sim/src/ROLE/*.cpp     -> $(B)/lib/libarmsim.a  (ROLE: kinematics, plant,
#                                  cspace, planning, sil, scenes,
#                                  ndplan: the n-D planner, Qhull + GLPK)
#   tools/tune/*.cpp            -> $(B)/lib/libarmtune.a (gain tuner, optimisers)
#   tools/pil/*.cpp             -> $(B)/lib/libarmpil.a  (PIL bridge)
#   tools/campaign/*.cpp        -> $(B)/lib/libarmcampaign.a (Monte-Carlo SIL campaigns)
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

# ---- sanitizer and fuzzer builds -------------------------------------------
# SANITIZE=FLAGS (make test-sanitize and make fuzz set it, each with its own
# B) adds FLAGS to every compile and link, C and C++ alike, by adding them to
# the compiler drivers.
ifneq ($(strip $(SANITIZE)),)
override CC := $(CC) $(SANITIZE)
override CXX := $(CXX) $(SANITIZE)
FW_NOFLOAT :=
endif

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
# MAIN_OPT, when set, replaces OPT for the objects of the programs' own
# sources (tests/, host_sim/apps/, tools/apps/: their mains, test cases,
# command lines), the libraries keeping OPT.  make test-sanitize sets it
# (SAN_MAIN_OPT, below).
ifneq ($(strip $(MAIN_OPT)),)
$(B)/obj/tests/%.o $(B)/obj/host_sim/apps/%.o $(B)/obj/tools/apps/%.o: override OPT = $(MAIN_OPT)
endif
DEPFLAGS   = -MMD -MP
SYS_EIGEN  = $(patsubst -I%,-isystem %,$(EIGEN_CFLAGS))
SYS_LCM    = $(patsubst -I%,-isystem %,$(LCM_CFLAGS))

# The firmware core: strict C11, and no floating point at all.  On x86-64
# -mgeneral-regs-only makes any float/double operation a compile error, so the
# build itself proves the control path is integer-only.  fw-purity (below)
# additionally checks that the firmware libraries (core, app layer, serial
# protocol) link nothing but a tiny libc allowlist.
# FW_NOFLOAT is empty only in the sanitizer and fuzzer builds (their runtime
# checks may use floating point); the normal build keeps the proof.
FW_NOFLOAT ?= -mgeneral-regs-only
FW_CFLAGS  := -std=c11 $(OPT) $(WARN) -Wpedantic -Wshadow -Wstrict-prototypes \
              -Wmissing-prototypes -Wdouble-promotion -Wvla -fno-common \
              $(FW_NOFLOAT) -Ifirmware/include
# Host C (demos, the LCM HAL, benches): floating point allowed.
HOST_CFLAGS = -std=c11 $(OPT) $(WARN) -Ifirmware/include -I$(B)/gen/lcm/c $(SYS_LCM)
CXXFLAGS_ARM = -std=c++17 $(OPT) $(WARN) -Ihost_sim/include -Ifirmware/include \
               -I$(B)/gen/lcm/cpp -I$(B)/gen/lcm/c $(SYS_EIGEN) $(SYS_LCM) $(SODIUM_CFLAGS) -pthread
# Only the tests see tests/ (armsil_test.h and the per-suite helpers).
TEST_CFLAGS   = $(HOST_CFLAGS) -Itests
TEST_CXXFLAGS = $(CXXFLAGS_ARM) -Itests
# Tools libraries: headers in tools/LIB/include/armLIB/, included as "armtune/x.hpp".
CXXFLAGS_ARM += -Itools/tune/include -Itools/pil/include -Itools/campaign/include
# The MPI C API only: mpi.h must not pull in the (removed-from-MPI-3) C++ bindings.
SYS_MPI      = $(patsubst -I%,-isystem %,$(MPI_CFLAGS)) -DOMPI_SKIP_MPICXX=1 -DMPICH_SKIP_MPICXX=1
# Qhull (reentrant) and GLPK serve only the n-D planner (host_sim/src/ndplan);
# --as-needed keeps them out of the programs that do not call it.
LDLIBS_ARM   = $(LCM_LIBS) $(SODIUM_LIBS) -Wl,--as-needed -lqhull_r -lglpk -Wl,--no-as-needed -lm -pthread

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
	@# lcm-gen 1.4 writes `{ p, T::getHash }` in the hash of a type that nests
	@# another (plan_request_t), a function pointer into void *, which C++
	@# refuses; LCM 1.5 casts it.  Cast it here the same way.
	sed -i 's/{ p, \([A-Za-z_0-9]*\)::getHash }/{ p, reinterpret_cast<void*>(\1::getHash) }/' $(B)/gen/lcm/cpp/armsil/*.hpp
	lcm-gen -p --ppath $(B)/gen/lcm/python $(LCM_DEFS)
	@touch $@
$(LCM_C_SRC): $(LCM_STAMP)
$(LCM_C_OBJ): %.o: %.c
	$(CC) -std=c11 $(OPT) -Wall -I$(B)/gen/lcm/c $(SYS_LCM) -c $< -o $@
$(LCM_LIB): $(LCM_C_OBJ)
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

# ---- firmware core -------------------------------------------------------
# The tuned gain table is generated, not committed: its one source is the
# JSON schedule arm_tune installs (docs/data/gain_table_tuned.json).
FW_GEN_SRC := $(B)/gen/firmware/gain_table_tuned.c
# In file-name order, as the wildcard alone gave it: the generated table is
# archived and linked where the committed one was (the same image bytes).
FW_SRC  := $(foreach n,$(sort $(notdir $(wildcard firmware/src/*.c) $(FW_GEN_SRC))),\
             $(filter %/$(n),$(wildcard firmware/src/*.c) $(FW_GEN_SRC)))
FW_OBJ  := $(patsubst %.c,$(B)/obj/%.o,$(FW_SRC))
FW_LIB  := $(B)/lib/libarmfw.a

$(B)/obj/firmware/src/%.o: firmware/src/%.c | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(FW_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(B)/obj/$(B)/gen/firmware/%.o: $(B)/gen/firmware/%.c | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(FW_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(FW_LIB): $(FW_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

FW_HOST_SRC := $(wildcard firmware/host/*.c)
FW_HOST_BIN := $(patsubst firmware/host/%.c,$(B)/bin/%,$(FW_HOST_SRC))
$(B)/obj/firmware/host/%.o: firmware/host/%.c | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(B)/bin/%: $(B)/obj/firmware/host/%.o $(FW_LIB)
	@mkdir -p $(@D)
	$(CC) $^ -lm -o $@

# ---- firmware application layer and serial protocol (C, like the core) --
# fw_node (the in-the-loop rules) and the serial link run on the target too:
# the same strict, integer-only flags as the core, and fw-purity checks them
# together with it.
FW_APP_SRC := $(wildcard firmware/app/*.c)
FW_APP_OBJ := $(patsubst %.c,$(B)/obj/%.o,$(FW_APP_SRC))
FW_APP_LIB := $(B)/lib/libarmfw_app.a
PROTO_SRC  := $(wildcard firmware/proto/*.c)
PROTO_OBJ  := $(patsubst %.c,$(B)/obj/%.o,$(PROTO_SRC))
PROTO_LIB  := $(B)/lib/libarmproto.a

$(B)/obj/firmware/app/%.o: firmware/app/%.c | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(FW_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(B)/obj/firmware/proto/%.o: firmware/proto/%.c | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(FW_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(FW_APP_LIB): $(FW_APP_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^
$(PROTO_LIB): $(PROTO_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

# ---- firmware LCM HAL (C, host only: the SIL transport) -------------------
FW_HAL_LCM_SRC := $(wildcard firmware/hal/lcm/*.c)
FW_HAL_LCM_OBJ := $(patsubst %.c,$(B)/obj/%.o,$(FW_HAL_LCM_SRC))
$(B)/obj/firmware/hal/lcm/%.o: firmware/hal/lcm/%.c $(LCM_STAMP) | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) $(DEPFLAGS) -c $< -o $@
# The wire layer is pure C (no LCM library, no heap, no floating point): it is
# built with the core's flags, which have no LCM include path, and fw-purity
# checks it with the firmware libraries.
LCM_WIRE_OBJ := $(B)/obj/firmware/hal/lcm/lcm_wire.o
$(LCM_WIRE_OBJ): firmware/hal/lcm/lcm_wire.c | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(FW_CFLAGS) $(DEPFLAGS) -c $< -o $@
# Everything but main_lcm.c is also archived for in-process use by libarmsim
# (the single-process SIL mode runs exactly these objects).
FW_HAL_LCM_LIB := $(B)/lib/libarmfw_hal_lcm.a
$(FW_HAL_LCM_LIB): $(filter-out %/main_lcm.o,$(FW_HAL_LCM_OBJ))
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^
$(B)/bin/arm_firmware: $(FW_HAL_LCM_OBJ) $(FW_APP_LIB) $(FW_LIB) $(LCM_LIB)
	@mkdir -p $(@D)
	$(CC) $^ $(LCM_LIBS) -lm -o $@

.PHONY: fw-purity
fw-purity: $(FW_LIB) $(FW_APP_LIB) $(PROTO_LIB) $(LCM_WIRE_OBJ)
ifeq ($(strip $(SANITIZE)),)
	@tools/fw-purity.sh $^
else
	@echo "fw-purity: not checked in a SANITIZE build (the sanitizer runtime is linked in); the normal build checks it"
endif

# ---- host simulation library and apps (C++17, Eigen) ---------------------
# One folder per role (host_sim/src/{kinematics,plant,cspace,planning,sil}/).
SIM_SRC := $(wildcard host_sim/src/*.cpp host_sim/src/*/*.cpp)
# The archive keeps only the file name of each member: a second NAME.o would
# silently replace the first.
SIM_SAME_NAME := $(strip $(foreach n,$(sort $(notdir $(SIM_SRC))),$(if $(word 2,$(filter %/$(n),$(SIM_SRC))),$(filter %/$(n),$(SIM_SRC)))))
ifneq ($(SIM_SAME_NAME),)
$(error host_sim/src: sources share a file name (rename one): $(SIM_SAME_NAME))
endif
SIM_OBJ := $(patsubst %.cpp,$(B)/obj/%.o,$(SIM_SRC))
SIM_LIB := $(B)/lib/libarmsim.a

$(B)/obj/%.o: %.cpp $(LCM_STAMP) | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_ARM) $(DEPFLAGS) -c $< -o $@
$(SIM_LIB): $(SIM_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

# ---- tools libraries: the gain tuner and the PIL bridge (C++17) ----------
# Used by the tools' apps, benches and tests only; they sit on libarmsim.
TUNE_SRC := $(wildcard tools/tune/*.cpp)
TUNE_OBJ := $(patsubst %.cpp,$(B)/obj/%.o,$(TUNE_SRC))
TUNE_LIB := $(B)/lib/libarmtune.a
PIL_SRC  := $(wildcard tools/pil/*.cpp)
PIL_OBJ  := $(patsubst %.cpp,$(B)/obj/%.o,$(PIL_SRC))
PIL_LIB  := $(B)/lib/libarmpil.a
CAMPAIGN_SRC := $(wildcard tools/campaign/*.cpp)
CAMPAIGN_OBJ := $(patsubst %.cpp,$(B)/obj/%.o,$(CAMPAIGN_SRC))
CAMPAIGN_LIB := $(B)/lib/libarmcampaign.a
$(CAMPAIGN_LIB): $(CAMPAIGN_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^
$(TUNE_LIB): $(TUNE_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^
$(PIL_LIB): $(PIL_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

# The generator of the firmware's tuned table (armtune/tuned_table.hpp, the
# writer arm_tune uses too).  It links no firmware code: libarmfw is built
# from its output.
GAIN_TABLE_GEN := $(B)/bin/arm_gain_table
$(GAIN_TABLE_GEN): $(B)/obj/tools/tune/gen/arm_gain_table.o $(TUNE_LIB) $(SIM_LIB)
	@mkdir -p $(@D)
	$(CXX) $^ -o $@
# Replaced only when its text changes, so that relinking the generator (any
# change to libarmtune or libarmsim) does not rebuild the firmware.
$(FW_GEN_SRC): docs/data/gain_table_tuned.json $(GAIN_TABLE_GEN)
	@mkdir -p $(@D)
	$(GAIN_TABLE_GEN) $< $@.new
	@if cmp -s $@.new $@; then rm $@.new; else mv $@.new $@; fi

APP_SRC := $(wildcard host_sim/apps/*.cpp tools/apps/*.cpp)
APP_BIN := $(foreach s,$(APP_SRC),$(B)/bin/$(basename $(notdir $(s))))
# Link order: each library before the ones it calls.
HOST_LIBS := $(CAMPAIGN_LIB) $(TUNE_LIB) $(PIL_LIB) $(SIM_LIB) $(FW_HAL_LCM_LIB) $(PROTO_LIB) $(FW_APP_LIB) $(FW_LIB) $(LCM_LIB)
define app_rule
$(B)/bin/$(basename $(notdir $(1))): $(patsubst %.cpp,$(B)/obj/%.o,$(1)) $(HOST_LIBS)
	@mkdir -p $$(@D)
	$$(CXX) $$^ $$(LDLIBS_ARM) -o $$@
endef
$(foreach s,$(APP_SRC),$(eval $(call app_rule,$(s))))
# The renderer is the only program that needs OSMesa (never add -lGL: it
# breaks OSMesa's software context) and libpng.
$(B)/bin/arm_render: LDLIBS_ARM += $(OSMESA_LIBS) $(PNG_LIBS)
# The MPI programs (the C API of OpenMPI; docs/campaigns.md).
MPI_APPS := arm_campaign arm_tune
$(foreach a,$(MPI_APPS),$(B)/obj/tools/apps/$(a).o): CXXFLAGS_ARM += $(SYS_MPI)
$(foreach a,$(MPI_APPS),$(B)/bin/$(a)): LDLIBS_ARM += $(MPI_LIBS)
# The programs that run OpenMPI or OSMesa, whose leaks at exit LeakSanitizer
# reports in the sanitizer build: tools/sanitize/no_leak_check.cpp turns leak
# detection off in these processes only (ASan and UBSan stay on; why: that
# file and docs/ci.md).  In the normal build it compiles to nothing.
NO_LEAK_CHECK_APPS := $(MPI_APPS) arm_render
$(foreach a,$(NO_LEAK_CHECK_APPS),$(B)/bin/$(a)): $(B)/obj/tools/sanitize/no_leak_check.o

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

# ---- the peer benchmark: OMPL side by side (bench-only dependency) ---------
# `make bench-peer` installs OMPL for itself (tools/bench/peer/install-peer-deps.sh),
# builds tools/bench/peer/bench_peer.cpp against it and runs it; `make all`
# and `make test` never touch OMPL.
PEER_BIN := $(B)/bench/bench_peer
$(B)/obj/tools/bench/peer/bench_peer.o: tools/bench/peer/bench_peer.cpp $(LCM_STAMP) | $(B)/deps.mk
	@tools/bench/peer/install-peer-deps.sh
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_ARM) -isystem /usr/include/ompl-1.5 $(DEPFLAGS) -c $< -o $@
$(PEER_BIN): $(B)/obj/tools/bench/peer/bench_peer.o $(HOST_LIBS)
	@mkdir -p $(@D)
	$(CXX) $^ -lompl -lboost_serialization -lboost_filesystem -lboost_system $(LDLIBS_ARM) -o $@
# PEER_ARGS: e.g. --before OLD/build/bin/arm_plan (an older build, compared
# side by side with build/bin/arm_plan in the same run), --scenes N, --no-rss.
PEER_ARGS ?=
.PHONY: bench-peer
bench-peer: $(PEER_BIN) $(B)/bin/arm_plan
	$(PEER_BIN) $(PEER_ARGS)

# ---- tests (CMocka, C and C++) -------------------------------------------
TEST_C_SRC   := $(wildcard tests/*/test_*.c)
TEST_CXX_SRC := $(wildcard tests/*/test_*.cpp)
TEST_BIN := $(patsubst tests/%.c,$(B)/tests/%,$(TEST_C_SRC)) \
            $(patsubst tests/%.cpp,$(B)/tests/%,$(TEST_CXX_SRC))
$(B)/obj/tests/%.o: tests/%.c $(LCM_STAMP) | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(TEST_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(B)/obj/tests/%.o: tests/%.cpp $(LCM_STAMP) | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CXX) $(TEST_CXXFLAGS) $(DEPFLAGS) -c $< -o $@
define test_rule
$(B)/tests/$(basename $(1:tests/%=%)): $(patsubst %,$(B)/obj/%.o,$(basename $(1))) $(HOST_LIBS)
	@mkdir -p $$(@D)
	$$(CXX) $$^ $$(CMOCKA_LIBS) $$(LDLIBS_ARM) -o $$@
endef
$(foreach s,$(TEST_C_SRC) $(TEST_CXX_SRC),$(eval $(call test_rule,$(s))))

# ---- fuzz harnesses (tests/fuzz/, docs/fuzzing.md) -----------------------
# tests/fuzz/fuzz_NAME.{c,cpp} defines LLVMFuzzerTestOneInput.  Every build
# links it with tests/fuzz/replay_main.c into $(B)/tests/fuzz/replay_NAME,
# which tests/fuzz/test_fuzz_corpora.sh runs on the committed corpus and
# reproducers (so `make test` and `make test-sanitize` replay them); `make
# fuzz` links it with libFuzzer into $(FUZZ_B)/fuzz/fuzz_NAME.
FUZZ_SRC  := $(wildcard tests/fuzz/fuzz_*.c tests/fuzz/fuzz_*.cpp)
FUZZ_NAMES := $(sort $(basename $(notdir $(FUZZ_SRC))))
FUZZ_REPLAY_BIN := $(patsubst fuzz_%,$(B)/tests/fuzz/replay_%,$(FUZZ_NAMES))
FUZZ_BIN := $(patsubst %,$(B)/fuzz/%,$(FUZZ_NAMES))
define fuzz_rule
$(B)/tests/fuzz/replay_$(patsubst fuzz_%,%,$(basename $(notdir $(1)))): $(patsubst %,$(B)/obj/%.o,$(basename $(1))) $(B)/obj/tests/fuzz/replay_main.o $(HOST_LIBS)
	@mkdir -p $$(@D)
	$$(CXX) $$^ $$(LDLIBS_ARM) -o $$@
$(B)/fuzz/$(basename $(notdir $(1))): $(patsubst %,$(B)/obj/%.o,$(basename $(1))) $(HOST_LIBS)
	@mkdir -p $$(@D)
	$$(CXX) -fsanitize=fuzzer $$^ $$(LDLIBS_ARM) -o $$@
endef
$(foreach s,$(FUZZ_SRC),$(eval $(call fuzz_rule,$(s))))

# ---- header check: every public header compiles on its own ---------------
FW_HDRS  := $(wildcard firmware/include/armfw/*.h firmware/include/armfw/*/*.h)
# Public contracts, and the private headers shared inside one role folder.
SIM_HDRS := $(wildcard host_sim/include/armsim/*.hpp host_sim/src/*/*.hpp \
              host_sim/include/armsim/ndplan/*.hpp \
              tools/tune/include/armtune/*.hpp tools/pil/include/armpil/*.hpp \
              tools/campaign/include/armcampaign/*.hpp)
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
ifeq ($(strip $(SANITIZE)),)
hdr-check: $(HDR_OK)
else
hdr-check:
	@echo "hdr-check: not run in a SANITIZE build (it checks no code); the normal build runs it"
endif

# ---- top-level targets ---------------------------------------------------
ALL_BIN := $(FW_HOST_BIN) $(APP_BIN) $(SCRIPT_BIN) $(B)/bin/arm_firmware
.PHONY: all test bench run run-all clean lcm lcm-route
# A SANITIZE build builds no benchmarks (no test runs them; `make bench`
# measures the normal build).
ALL_BENCH := $(if $(strip $(SANITIZE)),,$(BENCH_BIN))
all: $(FW_LIB) $(FW_APP_LIB) $(PROTO_LIB) $(FW_HAL_LCM_LIB) $(SIM_LIB) $(CAMPAIGN_LIB) $(TUNE_LIB) $(PIL_LIB) $(LCM_LIB) $(ALL_BIN) $(TEST_BIN) $(FUZZ_REPLAY_BIN) $(ALL_BENCH) fw-purity hdr-check
lcm: $(LCM_STAMP)

lcm-route:
	@tools/lcm-route.sh

# The programs the tests run besides their own: every app and script but
# the ones only the benchmarks run (tools/bench/bench_tube.sh), and the
# target images (the PIL tests boot them on QEMU).
BENCH_ONLY_APPS := arm_scenes arm_stepseq arm_tubecheck
TEST_RUNS_BIN   := $(filter-out $(patsubst %,$(B)/bin/%,$(BENCH_ONLY_APPS)) $(FW_HOST_BIN) $(B)/bin/arm_plot_gains,$(ALL_BIN))
# What the tests need, built and no more: the test programs, the corpus
# replayers and what the tests run.  A SANITIZE build (make test-sanitize)
# builds just that; the normal build's `make test` builds and checks
# everything first (`all`: benches, fw-purity, hdr-check and the rest).
TEST_NEEDS := $(TEST_BIN) $(FUZZ_REPLAY_BIN) $(TEST_RUNS_BIN) firmware-arm firmware-stm32
test: $(if $(strip $(SANITIZE)),$(TEST_NEEDS),all) lcm-route
	@tools/run-tests.sh $(B) $(sort $(TEST_BIN))

# ---- sanitizers and fuzzing (docs/fuzzing.md) ----------------------------
# make test-sanitize: the whole test suite, built with ASan + UBSan into its
# own build dir.  The firmware objects lose -mgeneral-regs-only there (the
# normal build proves the firmware integer-only); fw-purity is skipped.
SAN_B     ?= build/sanitize
SAN_FLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
# tests/sanitize_skip.txt names the test programs with no host code of the
# build under test (the Cortex-M image, shell tools): make test runs them,
# this one says SKIPPED with the reason.
# verify_asan_link_order=0: tools/run-tests.sh runs each program under
# stdbuf, whose LD_PRELOAD library comes before the ASan runtime (it only
# sets the stdout buffering); without it every CMocka program refuses to start.
# ARMSIL_ROOT: the Python tools (arm_report, arm_campaign_report) look for
# the repository two directories above their own, which from
# $(SAN_B)/bin/ is build/, not the root.
# No detect_leaks here: LeakSanitizer is on by default (x86-64 Linux), and
# the programs of NO_LEAK_CHECK_APPS turn it off for themselves, which a
# detect_leaks in ASAN_OPTIONS would override.
SAN_ENV   := ASAN_OPTIONS=abort_on_error=0:strict_string_checks=1:check_initialization_order=1:verify_asan_link_order=0 \
             UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
             ARMSIL_TEST_SKIP_LIST=tests/sanitize_skip.txt \
             ARMSIL_ROOT=$(CURDIR)
.PHONY: test-sanitize fuzz fuzz-build
# SAN_OPT: the sanitizer tree's libraries are built at -O1 (ASan's
# recommended level): gcc compiles them in far less time than at -O2, which
# is most of the target's cost (docs/ci.md, stage 3).  SAN_MAIN_OPT: the
# programs' own objects (MAIN_OPT) at -O0, which gcc compiles in about half
# the time of -O1; their run time does not change, the work being done in
# the libraries (docs/ci.md: test_lazy_map 100 s of CPU either way).
SAN_OPT      ?= -O1 -g
SAN_MAIN_OPT ?= -O0 -g
test-sanitize:
	$(SAN_ENV) $(MAKE) B=$(SAN_B) SANITIZE="$(SAN_FLAGS)" OPT="$(SAN_OPT)" MAIN_OPT="$(SAN_MAIN_OPT)" test

# make fuzz: every harness of tests/fuzz/ built with Debian's clang and
# libFuzzer (installed by tools/install-fuzz-deps.sh, for this target only)
# into $(FUZZ_B), each run for FUZZ_SECONDS from its committed corpus.  A
# crash fails the target and names the reproducer.
FUZZ_B       ?= build/fuzz
FUZZ_SECONDS ?= 30
FUZZ_FLAGS   := -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer \
                -fno-sanitize-recover=undefined
# Through ccache where there is one (config.mk's is for gcc; a clean CI
# machine may have none).
FUZZ_CCACHE  := $(shell command -v ccache >/dev/null 2>&1 && echo ccache)
fuzz:
	@tools/install-fuzz-deps.sh >/dev/null
	$(MAKE) B=$(FUZZ_B) CC="$(strip $(FUZZ_CCACHE) clang)" CXX="$(strip $(FUZZ_CCACHE) clang++)" SANITIZE="$(FUZZ_FLAGS)" fuzz-build
	@tools/run-fuzz.sh $(FUZZ_B) $(FUZZ_SECONDS) $(FUZZ_NAMES)
fuzz-build: $(FUZZ_BIN)

bench: all
	@tools/bench/run.sh $(B)

SCENARIO ?=
run: all lcm-route
	@tools/run-main.sh $(B) $(SCENARIO)

# ---- gain schedule (docs/tuning.md): re-tune from scratch, install the table
# --install writes docs/data/gain_table_tuned.json, from which the next build
# generates the firmware's table.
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

# ---- campaigns (docs/campaigns.md): render the per-run report of every
# failing run of a campaign, on demand (never all scenes).
CAMPAIGN ?=
.PHONY: campaign-runs
campaign-runs: $(B)/bin/arm_campaign $(B)/bin/arm_campaign_report $(B)/bin/arm_report $(B)/bin/arm_render \
               $(B)/bin/arm_cspace
	@test -n "$(CAMPAIGN)" || { echo "usage: make campaign-runs CAMPAIGN=DIR" >&2; exit 2; }
	@for i in $$($(B)/bin/arm_campaign_report $(CAMPAIGN) --failing); do \
	  $(B)/bin/arm_campaign --out $(CAMPAIGN) --render-run $$i || exit 1; done
	$(B)/bin/arm_campaign_report $(CAMPAIGN)

run-all: all lcm-route
	@tools/run-all.sh $(B)

clean:
	rm -rf $(B)

include firmware/targets/target.mk

-include $(shell find $(B)/obj -name '*.d' 2>/dev/null)
