/* Cortex-M on QEMU: console and exit through semihosting (set up in startup.c).
 * QEMU does not model cycle timing. Run with -icount shift=0 (the Makefile does), its virtual
 * clock advances 1 ns per executed instruction, and SysTick ticks once per 40 instructions on the
 * MPS2 boards (25 MHz SYSCLK) and once per 62.5 on the microbit (16 MHz): platform_cycles() counts
 * those ticks and the host turns them into instructions (fspgen mcu reports "instructions", never
 * "cycles"). */
#include "platform.h"

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SYST_MAX 0x00FFFFFFu

static uint32_t last_value, ticks;

void platform_init(void)
{
    SYST_RVR = SYST_MAX;
    SYST_CVR = 0u;
    SYST_CSR = 5u; /* enable, processor clock, no interrupt */
    last_value = SYST_CVR;
}

int platform_counts_cycles(void) { return 1; }

uint32_t platform_cycles(void)
{
    /* a 24-bit down-counter, extended in software: called at least once per 2^24 ticks */
    const uint32_t now = SYST_CVR;
    ticks += (last_value - now) & SYST_MAX;
    last_value = now;
    return ticks;
}

int platform_exit(int code) { return code; } /* startup.c hands main's value to exit() */
