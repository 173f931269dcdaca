/* Minimal Cortex-M start-up for QEMU's MPS2 boards (mps2-an385: M3, mps2-an386: M4F).
 * newlib's rdimon.specs crt0 does not boot there, so: a vector table at address 0, a reset
 * handler that copies .data, zeroes .bss, enables the FPU when there is one, opens the
 * semihosting console and exits through semihosting with main's return value. */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern int main(void);
extern void initialise_monitor_handles(void);

void reset_handler(void);
void _init(void);
void _fini(void);

static void default_handler(void)
{
    for (;;) {
    }
}

typedef union {
    uint32_t *stack;
    void (*handler)(void);
} vector_t;

__attribute__((section(".isr_vector"), used)) static const vector_t vectors[16] = {
    {.stack = &_estack},         {.handler = reset_handler},   {.handler = default_handler},
    {.handler = default_handler}, {.handler = default_handler}, {.handler = default_handler},
    {.handler = default_handler}, {.stack = 0},                  {.stack = 0},
    {.stack = 0},                 {.stack = 0},                  {.handler = default_handler},
    {.handler = default_handler}, {.stack = 0},                  {.handler = default_handler},
    {.handler = default_handler},
};

void reset_handler(void)
{
    uint32_t *src = &_sidata, *dst = &_sdata;
    while (dst < &_edata) *dst++ = *src++;
    for (dst = &_sbss; dst < &_ebss;) *dst++ = 0u;
#if defined(__ARM_FP)
    *(volatile uint32_t *)0xE000ED88u |= (0xFu << 20); /* CPACR: full access to CP10/CP11 */
    __asm volatile("dsb\n\tisb");
#endif
    initialise_monitor_handles();
    exit(main());
}

/* newlib's exit() runs __libc_fini_array, which wants these crti symbols. */
void _init(void) {}
void _fini(void) {}
