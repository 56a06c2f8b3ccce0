"""A copy of a binary that Valgrind 3.19 can run: its ``vmovq xmm, xmm`` instructions (VEX.66.0F
D6, register to register), which that Valgrind cannot decode (it stops with SIGILL, "unhandled
instruction bytes: 0xC5 0x79 0xD6 ..."), rewritten as ``vmovaps`` of the same registers
(VEX.0F 29: the same length, the same operands).

The two differ in one way: ``vmovq`` zeroes the destination's upper half, ``vmovaps`` copies
the source's. So the copy is for counting instructions under callgrind, not for its numbers:
the counts per function match the real binary's wherever no branch depends on those upper
halves (check the run still prints the same result). LLVM emits the register form by chance,
in some builds and not others, so a build that Valgrind cannot run is patched like this::

    python3 benches/valgrind_vmovq.py /tmp/tdbg/release/examples/bench_simulate /tmp/bench_simulate.vg
    BENCH_ONLY=vehicle BENCH_REPS=1 valgrind --tool=callgrind ... /tmp/bench_simulate.vg

(the instructions are found by ``objdump -d``; their file offsets from ``readelf -l``).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys


def patch(src: str, dst: str) -> int:
    """Write the patched copy of ``src`` to ``dst``; return how many instructions changed."""
    shutil.copy(src, dst)
    segments = []
    for line in subprocess.run(["readelf", "-lW", src], capture_output=True, text=True, check=True).stdout.splitlines():
        f = line.split()
        if f and f[0] == "LOAD":
            segments.append((int(f[2], 16), int(f[1], 16), int(f[4], 16)))  # address, offset, size in the file
    listing = subprocess.run(["objdump", "-d", src], capture_output=True, text=True, check=True).stdout
    # two-byte VEX (c5), prefix 66 (its low two bits 01), opcode d6, ModRM mod = 11 (registers)
    form = re.compile(r"^\s*([0-9a-f]+):\tc5 ([0-9a-f]{2}) d6 ([c-f][0-9a-f]) ", re.M)
    data = bytearray(open(dst, "rb").read())
    count = 0
    for m in form.finditer(listing):
        address, vex = int(m.group(1), 16), int(m.group(2), 16)
        offset = next(o + address - a for a, o, size in segments if a <= address < a + size)
        assert data[offset : offset + 3] == bytes([0xC5, vex, 0xD6]) and vex & 3 == 1
        # no prefix (pp = 00), opcode 29: vmovaps xmm/m128, xmm — ModRM's reg is the source
        # and its r/m the destination, as they were for D6
        data[offset + 1] = vex & ~3
        data[offset + 2] = 0x29
        count += 1
    with open(dst, "wb") as f:
        f.write(data)
    return count


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: valgrind_vmovq.py BINARY COPY")
    print(f"{patch(sys.argv[1], sys.argv[2])} instructions rewritten")
