#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "board.h"
#include "hal.h"
#include "logic/ring.h"
#include "logic/saturate.h"
#include "uart.h"

#define UART_UBRR ((uint16_t)(BOARD_F_CPU_HZ / (16u * BOARD_HOST_BAUD) - 1u))
#if BOARD_F_CPU_HZ % (16u * BOARD_HOST_BAUD) != 0
#error "BOARD_HOST_BAUD is not exact at BOARD_F_CPU_HZ with U2X0 = 0"
#endif

static volatile uint8_t rx_buf[UART_RX_SIZE];
static volatile uint8_t tx_buf[UART_TX_SIZE];
static struct ring uart_rx;   /* producer: RX ISR, consumer: main loop */
static struct ring uart_tx;   /* producer: main loop, consumer: UDRE ISR */
static volatile struct uart_stats uart_st;

void uart_init(void)
{
    ring_init(&uart_rx, rx_buf, UART_RX_SIZE);
    ring_init(&uart_tx, tx_buf, UART_TX_SIZE);
    UCSR0B = 0;
    UBRR0H = (uint8_t)(UART_UBRR >> 8);
    UBRR0L = (uint8_t)UART_UBRR;
    UCSR0A = 0;                                      /* U2X0 = 0, MPCM0 = 0 */
    UCSR0C = (uint8_t)((1 << UCSZ01) | (1 << UCSZ00)); /* async, 8 data, no parity, 1 stop */
    /* RXD0 is also the ISP's PDI: with the serial adapter unplugged nothing
     * drives it.  The receiver makes it an input whatever DDRE0 says, and
     * PORTE0 still switches its pull-up (ATmega128 data sheet, alternate
     * functions of port E): idle-high, no floating input, no false start
     * bits. */
    BOARD_DDR(PIN_HOST_RXD) &= (uint8_t)~BOARD_MASK(PIN_HOST_RXD);
    BOARD_PORT(PIN_HOST_RXD) |= BOARD_MASK(PIN_HOST_RXD);
    UCSR0B = (uint8_t)((1 << RXCIE0) | (1 << RXEN0) | (1 << TXEN0));
}

/* ---- the host link's byte I/O (hal.h) ---- */

uint8_t hal_rx_byte(uint8_t *byte)
{
    int16_t c = ring_get(&uart_rx);
    if (c < 0)
        return 0;
    *byte = (uint8_t)c;
    return 1;
}

uint8_t hal_tx_space(void)
{
    return ring_space(&uart_tx);
}

void hal_tx_write(const uint8_t *bytes, uint8_t n)
{
    uint8_t i = 0;
    while (i < n && ring_put(&uart_tx, bytes[i]))
        i++;
    if (i)
        UCSR0B |= (1 << UDRIE0);   /* single read-modify-write of an I/O bit: sbi */
}

void uart_get_stats(struct uart_stats *s)
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        s->framing = uart_st.framing;
        s->overrun = uart_st.overrun;
        s->rx_full = uart_st.rx_full;
    }
}

ISR(USART0_RX_vect)
{
    /* Status belongs to the byte in UDR0: read it first. */
    uint8_t st = UCSR0A;
    uint8_t b = UDR0;
    if (st & (1 << DOR0))
        SAT_INC16(uart_st.overrun);
    if (st & (1 << FE0)) {
        SAT_INC16(uart_st.framing);
        return;
    }
    if (!ring_put(&uart_rx, b))
        SAT_INC16(uart_st.rx_full);
}

ISR(USART0_UDRE_vect)
{
    int16_t b = ring_get(&uart_tx);
    if (b < 0) {
        UCSR0B &= (uint8_t)~(1 << UDRIE0);
        return;
    }
    UDR0 = (uint8_t)b;
}
