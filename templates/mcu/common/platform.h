/* What the test-vector runner needs from a board: a console, a cycle counter, a way to stop.
 * One implementation per target family (cortex-m/platform.c, avr/platform.c). */
#ifndef FSPGEN_PLATFORM_H
#define FSPGEN_PLATFORM_H

#include <stdint.h>

void platform_init(void);           /* console up (semihosting / UART), counters running */
int platform_counts_cycles(void);   /* 1 when platform_cycles() counts CPU cycles */
uint32_t platform_cycles(void);     /* free-running CPU cycle counter (wraps at 2^32) */
int platform_exit(int code);        /* end the emulation with this exit code */

#endif /* FSPGEN_PLATFORM_H */
