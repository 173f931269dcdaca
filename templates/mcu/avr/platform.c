/* ATmega328P (simavr): console on USART0, Timer1 as a CPU cycle counter, stop by sleeping
 * with interrupts off (simavr then quits). Timer1 runs without prescaler, so it counts CPU
 * cycles; its overflow interrupt extends it to 32 bits (about 30 cycles per 65536: noise). */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <stdio.h>

#include "platform.h"

static volatile uint16_t overflows;

ISR(TIMER1_OVF_vect) { ++overflows; }

static int uart_putc(char c, FILE *stream)
{
    (void)stream;
    while (!(UCSR0A & (1 << UDRE0))) {
    }
    UDR0 = (uint8_t)c;
    return 0;
}

static FILE console = FDEV_SETUP_STREAM(uart_putc, NULL, _FDEV_SETUP_WRITE);

void platform_init(void)
{
    UCSR0B = (uint8_t)(1 << TXEN0);
    stdout = &console;
    TCCR1A = 0u;
    TCCR1B = (uint8_t)(1 << CS10); /* clk/1 */
    TIMSK1 = (uint8_t)(1 << TOIE1);
    sei();
}

int platform_counts_cycles(void) { return 1; }

uint32_t platform_cycles(void)
{
    uint8_t sreg = SREG;
    uint16_t high, low;
    cli();
    low = TCNT1;
    high = overflows;
    if ((TIFR1 & (1 << TOV1)) && low < 0x8000u) ++high; /* overflowed, interrupt not yet served */
    SREG = sreg;
    return ((uint32_t)high << 16) | low;
}

int platform_exit(int code)
{
    cli();
    sleep_enable();
    sleep_cpu();
    return code;
}
