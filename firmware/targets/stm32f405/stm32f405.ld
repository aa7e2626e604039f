/*
 * Linker script for the STM32F405 (RM0090 2.3, memory map), as on the
 * chip and in QEMU's `-M netduinoplus2`:
 *   0x08000000  flash, 1 MB    -> vector table, code, rodata, .data load
 *                                 image (st-flash writes the .bin here;
 *                                 the chip aliases it at 0 to boot)
 *   0x20000000  SRAM1 + SRAM2, 112 + 16 KB, contiguous -> the stack, then
 *                                 .data, .bss
 *   0x10000000  CCM RAM, 64 KB (core data bus only: no DMA): unused, because
 *               QEMU 7.2's netduinoplus2 does not map it (a write there is
 *               a BusFault), and the image must run the same on both
 *
 * The stack sits at the BOTTOM of SRAM: an overflow runs below 0x20000000
 * into reserved address space and faults at once (BusFault, then HardFault),
 * instead of silently overwriting .bss as a stack above the data would.
 *
 * armsil holds this image to the same budget as every target (code <= 32 KB,
 * static RAM <= 16 KB, stack included; target.mk, tools/target-check.sh),
 * far below what the chip has, so the firmware still fits the small parts
 * a servo board might use.
 */
ENTRY(cm_reset_handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  CCM   (rw)  : ORIGIN = 0x10000000, LENGTH = 64K
}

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

  .stack (NOLOAD) :
  {
    __stack_limit__ = .;
    . = . + STACK_SIZE;
    . = ALIGN(8);
    __stack_top__ = .;
  } > RAM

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
}
