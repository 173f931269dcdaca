"""The microcontrollers ``fspgen mcu`` can build for: one ``Target`` record per part.

A new part of an existing family (Cortex-M, AVR) is one entry here; a new family adds a
``templates/mcu/<family>/`` folder with its Makefile, start-up and console. Importing this module
costs nothing (the CLI lists the names for ``--target``).
"""

from __future__ import annotations

from dataclasses import dataclass

from ...errors import FspgenError


@dataclass(frozen=True)
class Target:
    """One microcontroller the project can be generated for."""

    name: str
    family: str                      # templates/mcu/<family>/
    description: str
    tools: tuple[tuple[str, str], ...]  # (executable, Debian package)
    static_files: tuple[str, ...]    # copied verbatim from the family folder
    ram_bytes: int                   # of the real part, for the fit check
    vector_budget_bytes: int         # flash spent on embedded test vectors
    settings: tuple[tuple[str, str], ...] = ()
    nn_flash_bytes: int = 0          # most bytes of network weights (constant tables) the part takes
    instructions_per_tick: float = 0  # >0: the emulator's counter ticks once per this many instructions (QEMU -icount)

    @property
    def context(self) -> dict[str, str]:
        return dict(self.settings)


ARM_TOOLS = (("arm-none-eabi-gcc", "gcc-arm-none-eabi"), ("arm-none-eabi-size", "binutils-arm-none-eabi"),
             ("qemu-system-arm", "qemu-system-arm"), ("make", "make"))
MPS2_INSTRUCTIONS_PER_TICK = 40
"""QEMU -icount shift=0: 1 ns of virtual time per instruction; SysTick on the 25 MHz SYSCLK: 40 ns a tick."""
MICROBIT_INSTRUCTIONS_PER_TICK = 62.5
"""The microbit's SysTick runs at 16 MHz: 62.5 ns, so 62.5 instructions under -icount shift=0."""
TARGETS = {
    "cortex-m4": Target("cortex-m4", "cortex-m", "Cortex-M4F (QEMU mps2-an386, hardware float32)", ARM_TOOLS,
                        ("platform.c", "startup.c", "mps2.ld"), 4 << 20, 256 << 10,
                        (("machine", "mps2-an386"), ("linker_script", "mps2.ld"),
                         ("cpu_flags", "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16")),
                        instructions_per_tick=MPS2_INSTRUCTIONS_PER_TICK, nn_flash_bytes=3 << 20),
    "cortex-m3": Target("cortex-m3", "cortex-m", "Cortex-M3 (QEMU mps2-an385, software float)", ARM_TOOLS,
                        ("platform.c", "startup.c", "mps2.ld"), 4 << 20, 256 << 10,
                        (("machine", "mps2-an385"), ("linker_script", "mps2.ld"), ("cpu_flags", "-mcpu=cortex-m3 -mthumb")),
                        instructions_per_tick=MPS2_INSTRUCTIONS_PER_TICK, nn_flash_bytes=3 << 20),
    "cortex-m0": Target("cortex-m0", "cortex-m", "Cortex-M0 (QEMU microbit: nRF51822, 256 KB flash, 16 KB RAM, "
                        "software float)", ARM_TOOLS, ("platform.c", "startup.c", "microbit.ld"), 16 << 10, 32 << 10,
                        (("machine", "microbit"), ("linker_script", "microbit.ld"),
                         ("cpu_flags", "-mcpu=cortex-m0 -mthumb")), instructions_per_tick=MICROBIT_INSTRUCTIONS_PER_TICK,
                        nn_flash_bytes=160 << 10),
    "atmega328p": Target("atmega328p", "avr", "ATmega328P at 16 MHz (simavr, 32 KB flash, 2 KB RAM)",
                         (("avr-gcc", "gcc-avr"), ("avr-size", "binutils-avr"), ("simavr", "simavr"),
                          ("make", "make")),
                         ("platform.c",), 2048, 16 << 10, (("f_cpu", "16000000"), ("mcu", "atmega328p")),
                         nn_flash_bytes=12 << 10),
    # 8 KB RAM holds the buffers of 128 legs; test vectors stay in the first 64 KB of flash (pgm_read_float's reach)
    "atmega2560": Target("atmega2560", "avr", "ATmega2560 at 16 MHz (simavr, 256 KB flash, 8 KB RAM)",
                         (("avr-gcc", "gcc-avr"), ("avr-size", "binutils-avr"), ("simavr", "simavr"),
                          ("make", "make")),
                         ("platform.c",), 8192, 32 << 10, (("f_cpu", "16000000"), ("mcu", "atmega2560")),
                         nn_flash_bytes=24 << 10),  # with the vectors, inside pgm_read_float's first 64 KB
}
STACK_RESERVE = 384  # bytes of the 2 KB kept for the stack, printf and the controller's locals
RUN_TIMEOUT_S = 300


def target(name: str) -> Target:
    try:
        return TARGETS[name]
    except KeyError:
        raise FspgenError(f"unknown --target {name!r}; choose one of: {', '.join(TARGETS)}") from None

