# firmware/targets/target.mk -- the Cortex-M target image, included by the
# top-level Makefile (`include firmware/targets/target.mk`).
#
#   make firmware-arm   build/target/armsil_fw.elf + .bin (MPS2 AN386, Cortex-M4,
#                       QEMU -M mps2-an386) and build/target/armsil_bench.elf,
#                       print the size report, fail on floating point, heap or
#                       a blown budget (tools/target-check.sh)
#
# The image is the UNCHANGED firmware core (firmware/src/*.c) and its
# in-the-loop layer (firmware/app/fw_node.c), cross-compiled -mfloat-abi=soft
# so that any float operation would need a soft-float helper the check finds,
# plus the serial protocol (firmware/proto/) and the board (firmware/targets/).
# The host builds of the same layers (libarmfw_app.a, libarmproto.a) are
# rules of the top-level Makefile.

ARM_PREFIX  ?= arm-none-eabi-
ARM_CC      := $(ARM_PREFIX)gcc
ARM_AR      := $(ARM_PREFIX)ar
ARM_NM      := $(ARM_PREFIX)nm
ARM_SIZE    := $(ARM_PREFIX)size
ARM_OBJCOPY := $(ARM_PREFIX)objcopy
ARM_OBJDUMP := $(ARM_PREFIX)objdump

TGT_DIR   := $(B)/target
TGT_OBJ   := $(B)/obj/arm
TGT_BOARD := firmware/targets/mps2_an386
TGT_LDS   := $(TGT_BOARD)/mps2_an386.ld

# Budget the image is held to, so that it fits a small real Cortex-M4
# (docs/target.md): code <= 32 KB of flash, static RAM (data + bss, the
# waypoint queue and the stack reservation included) <= 16 KB.
TGT_CODE_MAX  := 32768
TGT_RAM_MAX   := 16384
TGT_STACK     := 3072

ARM_MCU    := -mcpu=cortex-m4 -mthumb -mfloat-abi=soft
ARM_CFLAGS := -std=c11 -Os -g $(ARM_MCU) -ffreestanding -ffunction-sections -fdata-sections \
              $(WARN) -Wpedantic -Wshadow -Wstrict-prototypes -Wmissing-prototypes \
              -Wdouble-promotion -Wvla -fno-common -Ifirmware/include -Ifirmware/targets
# -nostdlib: no C runtime, no newlib startup, no heap.  newlib-nano's libc is
# searched only for memcpy/memset and libgcc only for the 64-bit division
# helpers (__aeabi_ldivmod/__aeabi_uldivmod); the check proves nothing else
# came in.
ARM_LDBASE  := $(ARM_MCU) -nostdlib -Wl,--gc-sections \
               -Wl,--defsym=STACK_SIZE=$(TGT_STACK) -Wl,--no-warn-rwx-segments
ARM_LDFLAGS := $(ARM_LDBASE) -T $(TGT_LDS)
ARM_LDLIBS  := -Wl,--start-group -lc_nano -lgcc -Wl,--end-group

ARM_CORE_OBJ  := $(patsubst %.c,$(TGT_OBJ)/%.o,$(FW_SRC))
ARM_CORE_LIB  := $(TGT_DIR)/libarmfw_arm.a
# Board-independent: the firmware node and the serial protocol (the sources
# the main Makefile builds into libarmfw_app / libarmproto for the host); then
# the Armv7-M code every board shares, then the board's own.
ARM_NODE_SRC  := $(FW_APP_SRC) $(PROTO_SRC)
ARM_CM_SRC    := firmware/targets/cortex_m.c
ARM_APP_SRC   := $(ARM_NODE_SRC) $(ARM_CM_SRC) $(TGT_BOARD)/startup.c $(TGT_BOARD)/board.c
ARM_APP_OBJ   := $(patsubst %.c,$(TGT_OBJ)/%.o,$(ARM_APP_SRC))
ARM_FW_ELF    := $(TGT_DIR)/armsil_fw.elf
ARM_BENCH_ELF := $(TGT_DIR)/armsil_bench.elf

$(TGT_OBJ)/%.o: %.c | $(B)/deps.mk
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) $(DEPFLAGS) -c $< -o $@

$(ARM_CORE_LIB): $(ARM_CORE_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(ARM_AR) rcs $@ $^

$(ARM_FW_ELF): $(TGT_OBJ)/firmware/targets/main.o $(ARM_APP_OBJ) $(ARM_CORE_LIB) $(TGT_LDS) firmware/targets/target.mk
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_LDFLAGS) -Wl,-Map,$(@:.elf=.map) $(filter %.o %.a,$^) $(ARM_LDLIBS) -o $@

$(ARM_BENCH_ELF): $(TGT_OBJ)/firmware/targets/bench_main.o $(ARM_APP_OBJ) $(ARM_CORE_LIB) $(TGT_LDS) firmware/targets/target.mk
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_LDFLAGS) -Wl,-Map,$(@:.elf=.map) $(filter %.o %.a,$^) $(ARM_LDLIBS) -o $@

$(TGT_DIR)/%.bin: $(TGT_DIR)/%.elf
	$(ARM_OBJCOPY) -O binary $< $@

.PHONY: firmware-arm
firmware-arm: $(ARM_FW_ELF) $(TGT_DIR)/armsil_fw.bin $(ARM_BENCH_ELF)
	@tools/target-check.sh --elf $(ARM_FW_ELF) --lib $(ARM_CORE_LIB) --prefix $(ARM_PREFIX) \
	  --code-max $(TGT_CODE_MAX) --ram-max $(TGT_RAM_MAX)

all: firmware-arm

# ---- STM32F405 (issue 14): the image for a real servo board -------------------
#
#   make firmware-stm32  build/target/armsil_stm32f405.elf + .bin + .hex (QEMU
#                        -M netduinoplus2 runs the .elf), same checks and budget
#   make flash           write it to a board through an ST-LINK probe
#                        (tools/flash.sh: st-flash, or FLASH_TOOL=openocd)
#
# Same core, node, protocol and main loop as the MPS2 image (the same
# objects); only the board differs.
STM32_BOARD := firmware/targets/stm32f405
STM32_LDS   := $(STM32_BOARD)/stm32f405.ld
STM32_SRC   := $(ARM_NODE_SRC) $(ARM_CM_SRC) $(STM32_BOARD)/startup.c $(STM32_BOARD)/board.c \
               $(STM32_BOARD)/clock.c
STM32_OBJ   := $(patsubst %.c,$(TGT_OBJ)/%.o,$(STM32_SRC))
STM32_ELF   := $(TGT_DIR)/armsil_stm32f405.elf
STM32_BENCH_ELF := $(TGT_DIR)/armsil_stm32f405_bench.elf
STM32_IMAGES := $(STM32_ELF) $(STM32_ELF:.elf=.bin) $(STM32_ELF:.elf=.hex) $(STM32_BENCH_ELF)

$(STM32_ELF): $(TGT_OBJ)/firmware/targets/main.o $(STM32_OBJ) $(ARM_CORE_LIB) $(STM32_LDS) firmware/targets/target.mk
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_LDBASE) -T $(STM32_LDS) -Wl,-Map,$(@:.elf=.map) $(filter %.o %.a,$^) $(ARM_LDLIBS) -o $@

# The benchmark image (bench_main.c) on this board: instruction counts under
# QEMU -icount, checked against the budget by tests/pil/test_stm32_budget.sh.
$(STM32_BENCH_ELF): $(TGT_OBJ)/firmware/targets/bench_main.o $(STM32_OBJ) $(ARM_CORE_LIB) $(STM32_LDS) firmware/targets/target.mk
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_LDBASE) -T $(STM32_LDS) -Wl,-Map,$(@:.elf=.map) $(filter %.o %.a,$^) $(ARM_LDLIBS) -o $@

$(TGT_DIR)/%.hex: $(TGT_DIR)/%.elf
	$(ARM_OBJCOPY) -O ihex $< $@

.PHONY: firmware-stm32 flash
firmware-stm32: $(STM32_IMAGES)
	@tools/target-check.sh --elf $(STM32_ELF) --lib $(ARM_CORE_LIB) --prefix $(ARM_PREFIX) \
	  --code-max $(TGT_CODE_MAX) --ram-max $(TGT_RAM_MAX)

# The clock set-up built for the host, its register accesses routed to the
# model of RCC, flash, PWR and SysTick in tests/firmware/test_stm32_clock.c.
STM32_CLOCK_MODEL_OBJ := $(B)/obj/host-model/$(STM32_BOARD)/clock.o
$(STM32_CLOCK_MODEL_OBJ): $(STM32_BOARD)/clock.c | $(B)/deps.mk
	@mkdir -p $(@D)
	$(CC) $(FW_CFLAGS) -DCM_MMIO_HOST_MODEL $(DEPFLAGS) -c $< -o $@
$(B)/tests/firmware/test_stm32_clock: $(STM32_CLOCK_MODEL_OBJ)

# FLASH_TOOL=st-flash (default) or openocd; the tool is installed here, on
# first use, not by tools/install-deps.sh (make test does not need it).
FLASH_TOOL ?= st-flash
flash: firmware-stm32
	@tools/flash.sh --tool $(FLASH_TOOL) --elf $(STM32_ELF) --bin $(STM32_ELF:.elf=.bin)

all: firmware-stm32

