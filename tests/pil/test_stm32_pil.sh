#!/usr/bin/env bash
# Processor-in-the-loop with the STM32F405 image on QEMU's netduinoplus2
# (USART1, lockstep), chapter-8 scenario 1: the same checks as for the MPS2
# image (tests/pil/test_pil_matches_sil.sh): goal reached, no collision, a
# clean link, and trajectory.csv and telemetry.csv byte-identical to SIL.
B=${ARMSIL_BUILD:-build}
ARMSIL_PIL_MACHINE=netduinoplus2 ARMSIL_PIL_ELF=$B/target/armsil_stm32f405.elf \
  exec "$(dirname "$0")/test_pil_matches_sil.sh"
