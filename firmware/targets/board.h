/**
 * @file board.h
 * @brief The board interface a target image is built on.
 *
 * What every armsil target board provides to firmware/targets/main.c: the
 * control tick and a millisecond clock from SysTick, a byte-stream serial
 * port, a cycle counter for benchmarks.  On the MPS2 in QEMU there is no
 * motor hardware: the encoder counts arrive in SENSOR frames over the serial
 * link and the motor voltages leave in ACTUATOR frames (processor-in-the-
 * loop); a real board adds its encoder and PWM drivers (docs/target.md,
 * "Porting to a real board").
 *
 * Implemented for the Arm MPS2 + AN386 (Cortex-M4, QEMU `-M mps2-an386`) in
 * firmware/targets/mps2_an386/ and for the STM32F405 (a real servo-board
 * MCU; QEMU `-M netduinoplus2`) in firmware/targets/stm32f405/; what the
 * two share as Armv7-M cores is firmware/targets/cortex_m.c.
 */
#ifndef ARMSIL_TARGET_BOARD_H
#define ARMSIL_TARGET_BOARD_H

#include <stddef.h>
#include <stdint.h>

/** Start the clocks, the SysTick millisecond interrupt and the UART.  A
 *  board may then write one line of ASCII naming its clock (the STM32F405
 *  does); it holds no frame sync byte, so the host's frame decoder skips it. */
void board_init(void);

/** Milliseconds since board_init(), from the SysTick interrupt (wraps). */
uint32_t board_millis(void);

/** Deepest stack use since reset, bytes (the stack is painted at reset). */
uint32_t board_stack_used(void);

/**
 * Number of SysTick interrupts not yet claimed by board_take_tick(): the
 * free-running control tick.  Returns the count and clears it.
 */
uint32_t board_take_tick(void);

/**
 * Read the SysTick down-counter (processor clock, 24 bit).  Two reads less
 * than one SysTick period apart give the elapsed core clocks; the benchmark
 * uses it with QEMU's -icount to count instructions.
 */
uint32_t board_cycle_counter(void);

/**
 * Benchmark mode: SysTick becomes a free-running 24-bit down-counter of
 * processor clocks with its interrupt off (board_millis() then stops).
 */
void board_cycle_counter_free_run(void);

/** Stop the program (under QEMU with -semihosting: exit QEMU with status
 *  @p code; on hardware: halt at a breakpoint). */
void board_exit(int code);

/** Copy up to @p cap received bytes into @p buf (interrupt-fed ring buffer).
 *  @return number of bytes copied (0 if none). */
size_t board_uart_read(uint8_t *buf, size_t cap);

/** Number of received bytes lost because the ring buffer was full. */
uint32_t board_uart_overruns(void);

/** Blocking transmit of @p n bytes. */
void board_uart_write(const uint8_t *buf, size_t n);

/** Sleep until the next interrupt (WFI). */
void board_wait_for_interrupt(void);

#endif /* ARMSIL_TARGET_BOARD_H */
