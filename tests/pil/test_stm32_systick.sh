#!/usr/bin/env bash
# The STM32F405 image on QEMU's netduinoplus2 with the SysTick tick source:
# the same checks as for the MPS2 image (tests/pil/test_target_systick.sh):
# one control tick per 1 ms SysTick period, unasked STATUS and ACTUATOR
# frames, a new SENSOR sample used by the next ticks.  SysTick runs from the
# clock the board's clock set-up reports (on QEMU: the nominal 168 MHz), so
# a wrong reload would show as ticks at the wrong rate.
B=${ARMSIL_BUILD:-build}
ARMSIL_PIL_MACHINE=netduinoplus2 ARMSIL_PIL_ELF=$B/target/armsil_stm32f405.elf \
  exec "$(dirname "$0")/test_target_systick.sh"
