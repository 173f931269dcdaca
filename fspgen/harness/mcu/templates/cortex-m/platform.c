/* Cortex-M on QEMU: console and exit through semihosting (set up in startup.c).
 * QEMU does not model cycle timing, so no cycle counts are claimed here. */
#include "platform.h"

void platform_init(void) {}

int platform_counts_cycles(void) { return 0; }

uint32_t platform_cycles(void) { return 0u; }

int platform_exit(int code) { return code; } /* startup.c hands main's value to exit() */
