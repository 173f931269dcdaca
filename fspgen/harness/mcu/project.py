"""Generating, building and running the on-target test project (see ``harness/mcu``)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np

from ... import __version__
from ...errors import FspgenError
from ...resources import templates
from ...export import render
from ...export.lowering import Lowered, lower
from ...export import targets as export_targets
from ...export.emit import comment_text, simd_stack_bytes, table_rows, template_environment
from ...policy import Policy
from ...symbolic.syntax import C99
from ...writing import write_files
from ..recording import OPEN_LOOP_TOLERANCE, PREFIX, T_MAX, record
from ..toolchain import STRICT_FLAGS, require, run
from .targets import RUN_TIMEOUT_S, STACK_RESERVE, Target, target

MCU_DIR = templates("mcu")


def _io_bytes(policy: Policy) -> int:
    return 4 * (policy.obs_dim + policy.act_dim)


def check_fits(policy: Policy, tgt: Target) -> None:
    """Refuse, with the numbers, a controller whose I/O buffers alone cannot fit the part's RAM."""
    need = _io_bytes(policy)
    if tgt.ram_bytes - STACK_RESERVE < need:
        raise FspgenError(f"{policy.legs} legs need {need} B of RAM for the observation and action buffers; "
                          f"the {tgt.name} has {tgt.ram_bytes} B ({STACK_RESERVE} B kept for the stack)")


def check_network_fits(policy, tgt: Target) -> None:
    """Refuse a network whose weights cannot fit the part's flash, or whose step (I/O buffers, input and
    output rows, activation buffers: ``export.nn.stack_bytes``) cannot fit its RAM."""
    from ...export.nn import stack_bytes

    need = 4 * policy.parameters
    if need > tgt.nn_flash_bytes:
        raise FspgenError(f"the network's {policy.parameters} float32 weights need {need} B of flash; the "
                          f"{tgt.name} holds at most {tgt.nn_flash_bytes} B of constant tables")
    need = _io_bytes(policy) + stack_bytes(policy)
    if tgt.ram_bytes - STACK_RESERVE < need:
        raise FspgenError(f"the network's step needs {need} B of RAM (I/O buffers, its input and output rows "
                          f"and activation buffers); the {tgt.name} has {tgt.ram_bytes} B ({STACK_RESERVE} B "
                          "kept for the stack)")


def check_simd_fits(policy: Policy, tgt: Target, columns: int) -> None:
    """Refuse --math simd where it cannot help or its stack cannot fit: an AVR has no vector unit (its
    selects cost more than --math fast's tables save), and the simd step keeps ``columns`` bytes of per-leg
    arrays on the stack."""
    if tgt.family == "avr":
        raise FspgenError(f"--math simd is for hosts with a vector unit; on the {tgt.name} use --math fast "
                          "(table-driven: a third of simd's cycles on an AVR, and no per-leg columns in its RAM)")
    need = _io_bytes(policy) + columns
    if tgt.ram_bytes - STACK_RESERVE < need:
        raise FspgenError(f"--math simd at {policy.legs} legs needs up to {need} B of RAM (buffers and the step's "
                          f"per-leg columns); the {tgt.name} has {tgt.ram_bytes} B ({STACK_RESERVE} B kept for the stack)")


def make_vectors(policy: Policy, tgt: Target, count: int = 32, obs: np.ndarray | None = None,
                 ts: np.ndarray | None = None, recording: tuple[np.ndarray, np.ndarray] | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, observations, reference actions) to embed, as uint32/float32.

    Default cases come from reference rollouts (falls included), spread over the recording,
    every second one replayed at ``2^32-1-t`` so the on-target clock is checked where a float
    clock would have failed; ``recording`` (observations, step counters) reuses a caller's
    rollouts instead of recording new ones. The flash budget of the target caps the count.
    Given ``obs``/``ts`` are used as they are (e.g. crafted to hit every protected branch).
    """
    per_case = 4 * (policy.obs_dim + policy.act_dim + 1)
    count = max(1, min(count, tgt.vector_budget_bytes // per_case))
    if obs is None:
        rec_obs, rec_t = recording or record(policy, seeds=2)
        pick = np.unique(np.linspace(0, len(rec_obs) - 1, count).round().astype(int))
        obs, ts = rec_obs[pick], rec_t[pick].copy()
        ts[1::2] = T_MAX - ts[1::2]
    else:
        obs, ts = np.asarray(obs, dtype=np.float64)[:count], np.asarray(ts, dtype=np.int64)[:count]
    obs32 = obs.astype(np.float32)
    # the reference sees exactly the float32 inputs the target sees
    act = np.array([policy.act(o.astype(np.float64), int(t)) for o, t in zip(obs32, ts)], dtype=np.float32)
    return ts.astype(np.uint32), obs32, act


def _float_row(values: np.ndarray) -> str:
    return ", ".join(C99.number(float(v)) for v in values)


def project(policy: Policy, target_name: str, out_dir: Path, source: str = "policy.json", count: int = 32,
            obs: np.ndarray | None = None, ts: np.ndarray | None = None, lowered: Lowered | None = None,
            recording: tuple[np.ndarray, np.ndarray] | None = None, math: str = "libm") -> list[Path]:
    """Write the complete project for ``target_name`` into ``out_dir``; returns the files written."""
    tgt = target(target_name)
    check_fits(policy, tgt)
    if hasattr(policy, "weights"):  # a neural network: its weights in flash, its activations in RAM
        check_network_fits(policy, tgt)
        low = None
        digest = policy.digest()
    else:
        low = lowered or lower(policy)
        digest = low.digest
        if math == "simd":
            check_simd_fits(policy, tgt, simd_stack_bytes(policy, export_targets.get("c"), low))
    files: dict[str, str | bytes] = dict(render(policy, "c", PREFIX, source, lowered=low, math=math))
    t, o, a = make_vectors(policy, tgt, count, obs, ts, recording)
    env = template_environment(MCU_DIR)
    ctx = {"prefix": PREFIX, "PREFIX": PREFIX.upper(), "version": __version__, "target": tgt.name,
           "source": comment_text(Path(source).name), "digest": digest, "count": len(t),
           "tolerance": C99.number(OPEN_LOOP_TOLERANCE), "obs_dim": policy.obs_dim, "act_dim": policy.act_dim,
           "t_rows": table_rows([f"{int(v)}UL" for v in t]), "obs_rows": [_float_row(r) for r in o],
           "act_rows": [_float_row(r) for r in a], "strict_flags": " ".join(STRICT_FLAGS),
           "timeout": RUN_TIMEOUT_S, **tgt.context}
    rendered = {"main.c": "common/main.c.j2", "vectors.h": "common/vectors.h.j2",
                "Makefile": f"{tgt.family}/Makefile.j2"}
    for name, tpl in rendered.items():
        files[name] = env.get_template(tpl).render(**ctx)
    files["platform.h"] = (MCU_DIR / "common" / "platform.h").read_bytes()
    for name in tgt.static_files:
        files[name] = (MCU_DIR / tgt.family / name).read_bytes()
    return write_files(out_dir, files)


_SUMMARY = re.compile(r"fspgen-mcu .*")
_FIELD = re.compile(r"(\w+)=(\S+)")


def _sizes(size_output: str) -> dict[str, dict[str, int]]:
    """Per file (controller object, firmware): flash and static RAM from ``size -A``."""
    out: dict[str, dict[str, int]] = {}
    current = None
    for line in size_output.splitlines():
        if line.rstrip().endswith(":") and "section" not in line:
            current = line.split()[0]
            out[current] = {"flash": 0, "ram": 0}
            continue
        parts = line.split()
        if current is None or len(parts) < 2 or not parts[1].isdigit():
            continue
        name, size = parts[0], int(parts[1])
        if name.startswith((".text", ".rodata", ".isr_vector", ".ARM", ".init_array", ".fini_array", ".progmem")):
            out[current]["flash"] += size
        elif name.startswith(".data"):
            out[current]["flash"] += size  # initial values are stored in flash and copied to RAM
            out[current]["ram"] += size
        elif name.startswith((".bss", "COMMON", ".noinit")):
            out[current]["ram"] += size
    return out


def run_project(project_dir: Path, target_name: str) -> dict:
    """``make run`` and ``make size`` in a generated project; the on-target verdict and the figures."""
    tgt = target(target_name)
    for tool, package in tgt.tools:
        require(tool, package)
    run(["make", "-s", "-C", str(project_dir), "firmware.elf"], f"building the {tgt.name} project",
        timeout=RUN_TIMEOUT_S)
    sizes = _sizes(run(["make", "-s", "-C", str(project_dir), "size"], "size -A", timeout=60))
    try:  # the run's own exit code is the verdict, so it is not an error here
        proc = subprocess.run(["make", "-s", "-C", str(project_dir), "run"], capture_output=True, text=True,
                              timeout=RUN_TIMEOUT_S + 30)
    except subprocess.TimeoutExpired:
        raise FspgenError(f"the {tgt.name} emulator did not finish within {RUN_TIMEOUT_S} s") from None
    text = proc.stdout + proc.stderr
    summary = _SUMMARY.search(text)
    if summary is None:
        first = next((ln for ln in text.splitlines() if ln.strip()), "no output")
        raise FspgenError(f"the {tgt.name} run printed no result (exit {proc.returncode}): {first}")
    fields = dict(_FIELD.findall(summary.group(0)))
    controller = sizes.get(f"{PREFIX}.o", {"flash": 0, "ram": 0})
    firmware = sizes.get("firmware.elf", {"flash": 0, "ram": 0})
    result = {"target": tgt.name, "description": tgt.description, "legs": int(fields["legs"]),
              "vectors": int(fields["vectors"]), "max_abs_error": int(fields["max_err_e9"]) * 1e-9,
              "controller_flash": controller["flash"], "controller_ram": controller["ram"],
              "firmware_flash": firmware["flash"], "firmware_ram": firmware["ram"],
              "pass": proc.returncode == 0 and "RESULT PASS" in text}
    if "cycles_mean" in fields and tgt.instructions_per_tick:
        # QEMU -icount: the counter ticks once per N instructions; no timing model, so no cycles or rate
        result["instructions_per_step"] = round(int(fields["cycles_mean"]) * tgt.instructions_per_tick)
        result["instructions_resolution"] = tgt.instructions_per_tick
    elif "cycles_mean" in fields:
        result["cycles_per_step"] = int(fields["cycles_mean"])
        result["cycles_max"] = int(fields["cycles_max"])
        hz = float(tgt.context.get("f_cpu", 0))
        result["control_rate_hz"] = hz / max(1, int(fields["cycles_max"])) if hz else None
    if tgt.family == "avr" and firmware["ram"] > tgt.ram_bytes - STACK_RESERVE:
        result["pass"] = False
        result["note"] = (f"static RAM {firmware['ram']} B leaves less than {STACK_RESERVE} B of the "
                          f"{tgt.ram_bytes} B for the stack")
    return result


def describe(result: dict) -> str:
    """One human line per target run."""
    parts = [f"{result['vectors']} vectors, max |Δa| = {result['max_abs_error']:.1e}",
             f"controller {result['controller_flash']} B flash / {result['controller_ram']} B RAM",
             f"firmware {result['firmware_flash']} B / {result['firmware_ram']} B"]
    if "instructions_per_step" in result:
        parts.append(f"≈{result['instructions_per_step']} instructions/step (QEMU -icount, "
                     f"±{result['instructions_resolution']:g}; no cycle model)")
    if "cycles_per_step" in result:
        parts.append(f"{result['cycles_per_step']} cycles/step (max {result['cycles_max']}, "
                     f"{result['control_rate_hz']:.0f} Hz at 16 MHz)")
    if "note" in result:
        parts.append(result["note"])
    return ", ".join(parts)
