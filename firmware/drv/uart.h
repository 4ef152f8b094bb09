/*
 * uart.h - USART0 to the host at BOARD_HOST_BAUD (250000) 8N1, interrupt
 * driven in both directions through ring buffers (logic/ring.h).
 * Nothing here ever waits: a full TX ring refuses bytes, a full RX ring
 * drops them and counts it.
 */
#ifndef GYROCART_UART_H
#define GYROCART_UART_H

#include <stdbool.h>
#include <stdint.h>

#define UART_RX_SIZE 64u
#define UART_TX_SIZE 128u

struct uart_stats {
    uint16_t framing;     /* bytes received with a framing error (dropped) */
    uint16_t overrun;     /* hardware data overruns (DOR0: bytes lost before the ISR ran) */
    uint16_t rx_full;     /* bytes dropped because the RX ring was full */
};

void uart_init(void);

/* Next received byte, or -1 if none. */
int16_t uart_getc(void);
uint8_t uart_rx_count(void);

/* Queue a byte; false if the TX ring is full (nothing queued). */
bool uart_putc(uint8_t b);
/* Queue up to len bytes; returns how many were queued (a prefix). */
uint8_t uart_write(const uint8_t *buf, uint8_t len);
uint8_t uart_tx_space(void);

void uart_get_stats(struct uart_stats *s);

#endif
