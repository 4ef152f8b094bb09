/*
 * uart.h - USART0 to the host at BOARD_HOST_BAUD (250000) 8N1, interrupt
 * driven in both directions through ring buffers (logic/ring.h).
 * Nothing here ever waits: a full TX ring refuses bytes, a full RX ring
 * drops them and counts it.
 */
#ifndef GYROCART_UART_H
#define GYROCART_UART_H

#include <stdint.h>

#define UART_RX_SIZE 64u
#define UART_TX_SIZE 128u

struct uart_stats {
    uint16_t framing;     /* bytes received with a framing error (dropped) */
    uint16_t overrun;     /* hardware data overruns (DOR0: bytes lost before the ISR ran) */
    uint16_t rx_full;     /* bytes dropped because the RX ring was full */
};

void uart_init(void);

/* Byte I/O through the rings: hal_rx_byte(), hal_tx_space(), hal_tx_write()
 * (hal.h). */

void uart_get_stats(struct uart_stats *s);

#endif
