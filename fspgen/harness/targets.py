"""Microcontroller targets: compiler, flags and emulator for each (see harness/mcu.py)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Target:
    name: str
    template: str            # folder under templates/mcu/
    cc: str
    cc_package: str
    cflags: tuple[str, ...]
    emulator: str
    emulator_package: str
    clock_hz: int


TARGETS: dict[str, Target] = {t.name: t for t in (
    Target("cortex-m4", "cortex-m", "arm-none-eabi-gcc", "gcc-arm-none-eabi",
           ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"),
           "qemu-system-arm", "qemu-system-arm", 25_000_000),
    Target("cortex-m3", "cortex-m", "arm-none-eabi-gcc", "gcc-arm-none-eabi",
           ("-mcpu=cortex-m3", "-mthumb", "-mfloat-abi=soft"),
           "qemu-system-arm", "qemu-system-arm", 25_000_000),
    Target("atmega328p", "avr", "avr-gcc", "gcc-avr", ("-mmcu=atmega328p",),
           "simavr", "simavr", 16_000_000),
)}
