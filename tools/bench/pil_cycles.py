#!/usr/bin/env python3
"""Cycles of one control step on a real Cortex-M4F, from the instructions the emulated target ran.

QEMU counts instructions, not cycles. This runs `flexlink run --pil` with QEMU's instruction trace
(`-d in_asm,exec,nochain`: every translated block's instructions, every block executed), takes the
blocks between the firmware's `step_begins` and `step_ends` markers, and prices each instruction
with the Cortex-M4's published timings (ARM Cortex-M4 Technical Reference Manual, r0p1, table 3-1,
and its FPU chapter, table 7-1). Where the manual gives a range the model does too:

- a pipeline refill P after a taken branch is 1 to 3 cycles;
- a single load or store takes 2 cycles, 1 when it pipelines with its neighbour;
- an IT instruction is folded (0) or takes 1;
- SDIV/UDIV take 2 to 12.

Memory is taken as zero-wait-state (a part at 120 MHz running from flash adds wait states unless its
cache or accelerator hides them). Usage, from the repository root, after building the firmware
(`cd controller/pil && cargo build --release`) and flexlink (`cargo build --release`):

    python3 tools/bench/pil_cycles.py [SCENARIO ...]
"""
import os
import re
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FLEXLINK = os.path.join(ROOT, "target/release/flexlink")
MHZ = 120.0
# Seconds of each run traced (the trace takes about 0.4 GB per simulated second).
SECS = 1.0

INSN = re.compile(r"^0x([0-9a-f]+):\s+([0-9a-f]{4})(?: ([0-9a-f]{4}))?\s+(\S+)\s*(.*)$")
TRACE = re.compile(r"^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/")
CONDS = ("eq", "ne", "cs", "hs", "cc", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le", "al")


def base(mnemonic):
    """The mnemonic without width suffix, flag-setting s or condition."""
    m = mnemonic.lower().split(".")[0]
    return m


def regs(operands):
    """Registers in a register list `{r4, r5, lr}` (a range d8-d9 counts its members)."""
    inside = operands[operands.find("{") + 1 : operands.find("}")]
    n = 0
    for part in inside.split(","):
        part = part.strip()
        if "-" in part:
            a, b = part.split("-")
            n += int(b[1:]) - int(a[1:]) + 1
        elif part:
            n += 1
    return n, inside


def cost(mn, ops, taken):
    """(min, max) cycles of one instruction; `taken` for the block's last instruction."""
    full = mn.lower()
    m = base(mn)
    P = (1, 3)
    if m.startswith("v"):
        if m in ("vdiv", "vsqrt"):
            return (14, 14)
        if m in ("vmla", "vmls", "vnmla", "vnmls", "vfma", "vfms", "vfnma", "vfnms"):
            return (3, 3)
        if m in ("vldr", "vstr"):
            return (2, 2)
        if m in ("vpush", "vpop", "vldm", "vstm", "vldmia", "vstmia", "vstmdb", "vldmdb"):
            n, inside = regs(ops)
            words = n * (2 if "d" in inside else 1)
            return (1 + words, 1 + words)
        if m == "vmov" and ops.count(",") >= 2:
            return (2, 2)
        return (1, 1)
    if m in ("it", "ite", "itt", "itee", "itte", "ittt", "itet", "iteee", "ittee", "itete", "ittte", "itett", "iteet", "ittet", "itttt", "iteet"):
        return (0, 1)
    if m.startswith("it") and len(m) <= 5 and set(m[2:]) <= set("te"):
        return (0, 1)
    if m in ("push", "pop", "ldm", "stm", "ldmia", "stmia", "ldmdb", "stmdb", "ldmfd", "stmfd"):
        n, inside = regs(ops)
        extra = P if "pc" in inside else (0, 0)
        return (1 + n + extra[0], 1 + n + extra[1])
    if m in ("ldrd", "strd"):
        return (3, 3)
    if re.fullmatch(r"(ldr|str)(b|h|sb|sh|ex|exb|exh|t|bt|ht)?", m):
        if m.startswith("ldr") and ops.lstrip().startswith("pc"):
            return (2 + P[0], 2 + P[1])
        return (1, 2)
    if m in ("sdiv", "udiv"):
        return (2, 12)
    if m in ("mla", "mls"):
        return (2, 2)
    if m in ("tbb", "tbh"):
        return (2 + P[0], 2 + P[1])
    if m in ("bl", "blx", "bx"):
        return (1 + P[0], 1 + P[1])
    if m in ("cbz", "cbnz") or m == "b" or (m.startswith("b") and m[1:] in CONDS):
        return (1 + P[0], 1 + P[1]) if taken else (1, 1)
    if m in ("dmb", "dsb", "isb"):
        return (1, 4)
    if m.startswith("mov") and ops.lstrip().startswith("pc"):
        return (1 + P[0], 1 + P[1])
    return (1, 1)


def steps(log, begin, end):
    """Per step between the markers: (instructions, min cycles, max cycles). One pass over the
    trace: a block's instructions are printed before it first executes; whether its last
    instruction branched is known from the next block executed."""
    blocks, cur, out = {}, None, []
    inside, acc, pending = False, None, None

    def price(insns, nxt):
        for k, (addr, size, mn, ops) in enumerate(insns):
            taken = k == len(insns) - 1 and nxt != addr + size
            lo, hi = cost(mn, ops, taken)
            acc[0] += 1
            acc[1] += lo
            acc[2] += hi

    with open(log, errors="replace") as f:
        for line in f:
            m = INSN.match(line)
            if m:
                addr = int(m.group(1), 16)
                if cur is None:
                    cur = []
                    blocks[addr] = cur
                cur.append((addr, 4 if m.group(3) else 2, m.group(4), m.group(5)))
                continue
            cur = None
            t = TRACE.match(line)
            if not t:
                continue
            pc = int(t.group(1), 16)
            if pending is not None:
                price(pending, pc)
                pending = None
            if pc == begin:
                inside, acc = True, [0, 0, 0]
            elif pc == end and inside:
                out.append(tuple(acc))
                inside = False
            elif inside and pc in blocks:
                pending = blocks[pc]
    return out


def symbol_address(log, name):
    """The start address of the block QEMU names with a symbol containing `name`."""
    with open(log, errors="replace") as f:
        lines = iter(f)
        for line in lines:
            if line.startswith("IN: ") and name in line:
                m = INSN.match(next(lines))
                if m:
                    return int(m.group(1), 16)
    raise SystemExit(f"no block named {name} in the trace")


def main():
    scenarios = sys.argv[1:] or [
        "scenarios/paper-as-run-intelligent.toml",
        "scenarios/paper-as-run-adaptive.toml",
        "scenarios/hub-pd.toml",
    ]
    print(f"| scenario | steps traced | instructions (median) | cycles, model (median, min-max) | us at {MHZ:.0f} MHz |")
    print("|---|---|---|---|---|")
    for sc in scenarios:
        with tempfile.TemporaryDirectory() as d:
            log = os.path.join(d, "trace.log")
            wrapper = os.path.join(d, "qemu")
            with open(wrapper, "w") as f:
                f.write(f'#!/bin/sh\nexec qemu-system-arm "$@" -d in_asm,exec,nochain -D {log}\n')
            os.chmod(wrapper, 0o755)
            env = dict(os.environ, FLEXLINK_QEMU=wrapper)
            subprocess.run(
                [FLEXLINK, "run", sc, "--set", f"duration_secs={SECS}", "--pil", "--no-mcap"],
                cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            )
            s = steps(log, symbol_address(log, "pil_step_begins"), symbol_address(log, "pil_step_ends"))
        n = statistics.median(x[0] for x in s)
        lo = statistics.median(x[1] for x in s)
        hi = statistics.median(x[2] for x in s)
        print(f"| {os.path.basename(sc)} | {len(s)} | {n:.0f} | {lo:.0f}-{hi:.0f} | {lo / MHZ:.1f}-{hi / MHZ:.1f} |")


if __name__ == "__main__":
    main()
