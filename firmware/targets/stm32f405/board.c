/*
 * STM32F405 implementation of firmware/targets/board.h: the clock tree
 * (clock.c), SysTick at the control rate from HCLK, and USART1 on PA9 (TX)
 * / PA10 (RX) with interrupt-driven receive and transmit rings (the rest is
 * the shared ../cortex_m.c).  USART1 is the port QEMU's netduinoplus2
 * connects to its first -serial, and on APB2 it has the fastest clock.
 */
#include "../board.h"
#include "clock.h"
#include "stm32f405_regs.h"

/* 8N1.  A lockstep tick of today's link moves 35 bytes in and 184 out
 * (docs/target.md, "Link budget"), 1.84 Mbit/s at 1 kHz: at this rate a
 * lockstep HIL run goes at about half real time until the link is
 * compacted.  921,600 baud is what common USB-serial adapters carry; from
 * 84 MHz, BRR 91 gives 923,077 baud (+0.16 %). */
#define BOARD_UART_BAUD 921600
#define STR_(x) #x
#define STR(x) STR_(x)

/* Below SysTick (priority 0), so the millisecond clock never waits for a
 * burst of bytes.  The F405 implements the top 4 bits. */
#define USART1_PRIORITY 0x40u

/* What the board runs on (a debugger can read it too). */
static stm32_clocks_t s_clocks;
static cm_ring_t s_tx;

void USART1_IRQHandler(void);

void USART1_IRQHandler(void)
{
    /* Receive: RXNE is level-triggered (no acknowledge to get wrong); the
     * SR-then-DR read also clears an overrun, counted as a lost byte. */
    uint32_t sr = USART_SR(USART1_BASE);
    if (sr & USART_SR_ORE) {
        cm_uart_rx_lost();
        if (!(sr & USART_SR_RXNE))
            (void)USART_DR(USART1_BASE);
    }
    while (sr & USART_SR_RXNE) {
        cm_uart_rx_put((uint8_t)USART_DR(USART1_BASE));
        sr = USART_SR(USART1_BASE);
    }
    /* Transmit: fill the data register while it is empty; with the ring
     * drained, stop the TXE interrupt (board_uart_write() restarts it). */
    if (USART_CR1(USART1_BASE) & USART_CR1_TXEIE) {
        while (USART_SR(USART1_BASE) & USART_SR_TXE) {
            uint8_t b;
            if (!cm_ring_get(&s_tx, &b)) {
                USART_CR1(USART1_BASE) &= ~USART_CR1_TXEIE;
                break;
            }
            USART_DR(USART1_BASE) = b;
        }
    }
}

/* Start (or keep going) the interrupt-driven transmission.  The ISR clears
 * TXEIE in the same register, so the read-modify-write runs with interrupts
 * masked.  Setting the interrupt pending by hand as well costs one ISR entry
 * on silicon (which raises the TXE interrupt by itself) and is what makes
 * transmission work at all on QEMU 7.2, whose USART model raises its
 * interrupt for RXNE only, never for TXE. */
static void tx_start(void)
{
    cm_irq_disable();
    USART_CR1(USART1_BASE) |= USART_CR1_TXEIE;
    NVIC_ISPR(USART1_IRQn) = NVIC_BIT(USART1_IRQn);
    cm_irq_enable();
}

static void write_str(const char *s)
{
    for (; *s != '\0'; s++)
        board_uart_write((const uint8_t *)s, 1);
}

static void usart1_init(uint32_t pclk2_hz)
{
    RCC_AHB1ENR |= RCC_AHB1ENR_GPIOAEN;
    RCC_APB2ENR |= RCC_APB2ENR_USART1EN;
    (void)RCC_APB2ENR; /* the delay RM0090 asks for after a clock enable */
    /* PA9 = TX, PA10 = RX: alternate function 7, high speed; RX pulled up
     * so an unconnected line idles high instead of reading noise. */
    GPIOA_MODER = (GPIOA_MODER & ~(0xFu << 18)) | (GPIO_MODER_AF << 18) | (GPIO_MODER_AF << 20);
    GPIOA_OSPEEDR = (GPIOA_OSPEEDR & ~(0xFu << 18)) | (GPIO_OSPEED_HIGH << 18) | (GPIO_OSPEED_HIGH << 20);
    GPIOA_PUPDR = (GPIOA_PUPDR & ~(0xFu << 18)) | (GPIO_PUPD_UP << 20);
    GPIOA_AFRH = (GPIOA_AFRH & ~(0xFFu << 4)) | (GPIO_AF7_USART1 << 4) | (GPIO_AF7_USART1 << 8);

    USART_CR1(USART1_BASE) = 0;
    /* 16x oversampling: BRR = f / baud (mantissa . 4-bit fraction), rounded. */
    USART_BRR(USART1_BASE) = (pclk2_hz + BOARD_UART_BAUD / 2u) / BOARD_UART_BAUD;
    USART_CR2(USART1_BASE) = 0; /* 1 stop bit */
    USART_CR3(USART1_BASE) = 0; /* no flow control, no DMA */
    USART_CR1(USART1_BASE) = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
    NVIC_IPR_BYTE(USART1_IRQn) = USART1_PRIORITY;
    NVIC_ICPR(USART1_IRQn) = NVIC_BIT(USART1_IRQn);
    NVIC_ISER(USART1_IRQn) = NVIC_BIT(USART1_IRQn);
}

void board_init(void)
{
    stm32_clock_init(&s_clocks);
    cm_systick_start(s_clocks.hclk_hz);
    usart1_init(s_clocks.pclk2_hz);
    /* One line of ASCII before the first frame, for whoever opens the port
     * (the link's frame decoder skips it: it holds no sync byte). */
    write_str("armsil stm32f405: ");
    write_str(stm32_clock_describe(s_clocks.source));
    write_str("; USART1 PA9/PA10 " STR(BOARD_UART_BAUD) " 8N1\r\n");
}

void board_uart_write(const uint8_t *buf, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        if (!cm_ring_put(&s_tx, buf[i])) {
            tx_start(); /* full: make sure the interrupt drains it, then wait */
            while (!cm_ring_put(&s_tx, buf[i])) {
            }
        }
    }
    tx_start();
}
