"""``fspgen mcu``: a microcontroller test project around the exported C controller.

The project (shape in ``templates/mcu/``) holds the controller files, a test-vector
runner (``main.c``), the board's start-up and console (``platform.c``, plus a vector
table and linker script on Cortex-M) and ``vectors.h``: observations recorded from the
reference policy, each with its step counter and the reference's action. ``make run``
builds it with Debian's cross toolchain and runs it on an emulator (QEMU's MPS2 boards,
simavr's ATmega328P), which checks every vector on target and prints PASS/FAIL;
``run_project`` also reads flash/RAM from ``size -A`` and, on AVR, cycles per step.

Modules: ``targets`` (the registry of parts; light, the CLI lists it), ``project`` (generate,
build, run, read the figures) and ``templates/mcu/<family>/`` (the project's files).
"""
