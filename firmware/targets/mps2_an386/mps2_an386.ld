/*
 * Linker script for the Arm MPS2 board with the AN386 FPGA image
 * (Cortex-M4), as QEMU's `-M mps2-an386` models it.
 *
 * Memory map used (AN386 / QEMU hw/arm/mps2.c):
 *   0x00000000  ZBT SSRAM1, 4 MB   -> "FLASH": vector table, code, rodata,
 *                                     .data load image (QEMU loads the ELF here)
 *   0x20000000  ZBT SSRAM2/3, 4 MB -> "RAM": .data, .bss, stack
 * The board budget armsil holds itself to is far smaller (code <= 32 KB,
 * static RAM <= 16 KB, checked by tools/target-check.sh against TGT_CODE_MAX
 * and TGT_RAM_MAX of firmware/targets/target.mk), so the same image
 * fits a small real MCU; porting means changing the two MEMORY lines below.
 */
ENTRY(cm_reset_handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* Main stack, reserved as a section so that it counts in the static-RAM
 * figure and an overflow of RAM is a link error, not a run-time surprise. */
STACK_SIZE = DEFINED(STACK_SIZE) ? STACK_SIZE : 0x800;

SECTIONS
{
  .text :
  {
    KEEP(*(.isr_vector))
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx :
  {
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
  } > FLASH

  .data :
  {
    . = ALIGN(4);
    __data_start__ = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end__ = .;
  } > RAM AT > FLASH
  __data_load__ = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start__ = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end__ = .;
  } > RAM

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    __stack_limit__ = .;
    . = . + STACK_SIZE;
    . = ALIGN(8);
    __stack_top__ = .;
  } > RAM

}
