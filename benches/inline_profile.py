"""Where an inlined function's instructions come from: a callgrind profile charged to the
source lines of one function that the code was inlined into, by the binary's line tables.

The one-state recursions are single functions after inlining (``aba_avx2`` holds the whole
ABA, its spatial algebra and its body forces), so ``callgrind_annotate`` charges most of their
instructions to ``simd/mod.rs`` or ``core::ops::arith``. This walks each instruction's chain of
inlined frames (``addr2line -i``) out to the innermost frame of ``--within`` (``aba_t``) and
charges it to that frame's line and the call made there::

    CARGO_PROFILE_RELEASE_DEBUG=line-tables-only CARGO_TARGET_DIR=/tmp/tdbg \\
        cargo build --release -p hydroarm --example bench_simulate
    BENCH_ONLY=vehicle BENCH_REPS=1 BENCH_RECORD=false valgrind --tool=callgrind \\
        --dump-instr=yes --compress-pos=no --compress-strings=no --callgrind-out-file=cg.out \\
        /tmp/tdbg/release/examples/bench_simulate
    python3 benches/inline_profile.py cg.out /tmp/tdbg/release/examples/bench_simulate \\
        --function aba_avx2 --within aba_t --calls 40001

(``--calls``: the function's call count, from ``callgrind_annotate --inclusive=yes`` or the
run; the counts are then per call.) ``--line aba.rs:80`` instead lists the whole chains
under one line of ``--within``. ``--mix`` counts the function's executed instructions by
kind instead (FMA, multiply, add, shuffle, load/store, integer; by ``objdump``), with
``--kind shuffle`` charging one kind to the lines: how session 17 saw that ``aba_avx2``
executed no FMA at all. Valgrind 3.19 stops at a VEX encoding LLVM emits in some
builds (``vmovq`` register to register, SIGILL): ``benches/valgrind_vmovq.py`` writes a copy
of the binary it can run, for the counts.
"""

from __future__ import annotations

import argparse
import collections
import re
import subprocess


def costs(path: str, function: str) -> collections.Counter:
    """Instruction counts by address of the functions whose name ends with ``function``
    (self cost: the inclusive lines after ``calls=`` are skipped)."""
    counts: collections.Counter = collections.Counter()
    current, skip = None, False
    with open(path) as f:
        for line in f:
            if line.startswith("fn="):
                current, skip = line[3:].strip(), False
            elif line.startswith("calls="):
                skip = True
            elif line.startswith("0x"):
                if skip:
                    skip = False
                elif current and current.endswith(function):
                    fields = line.split()
                    counts[int(fields[0], 16)] += int(fields[2])
    return counts


def chains(binary: str, addresses) -> dict:
    """Each address's inlined frames, innermost first: ``(name, file:line)``; the name is the
    function that contains the line (the first frame's name is the outer function's, as
    ``addr2line`` prints it)."""
    out = subprocess.run(
        ["addr2line", "-e", binary, "-i", "-f", "-C", "-a", *map(hex, addresses)], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    frames: dict = {}
    address, k = None, 0
    while k < len(out):
        if out[k].startswith("0x"):
            address = int(out[k], 16)
            frames[address] = []
            k += 1
        else:
            frames[address].append((out[k], out[k + 1].split("/")[-1].split(" ")[0]))
            k += 2
    return frames


def kind(op: str, args: str) -> str:
    """An x86 instruction's kind, by its mnemonic (and, for moves, whether it touches memory)."""
    if re.match(r"vfn?m(add|sub)", op):
        k = "fma"
    elif re.match(r"v?mul[sp]d", op):
        k = "mul"
    elif re.match(r"v?(add|sub)[sp]d", op):
        k = "add"
    elif re.match(r"v?(div|sqrt)[sp]d", op):
        k = "div/sqrt"
    elif re.match(r"v?(perm|shuf|unpck|blend|insert|extract|movddup|broadcast|movhl|movlh)", op):
        k = "shuffle"
    elif re.match(r"v?mov", op) and op not in ("mov", "movq", "movl") and "(" in args:
        k = "fp load/store"
    elif re.match(r"v?mov(ap|up|sd|q)", op):
        k = "fp move"
    elif op.startswith("v"):
        k = "other vector"
    else:
        k = "integer/branch"
    return k + (" (zmm)" if "zmm" in args else " (ymm)" if "ymm" in args else "")


def mnemonics(binary: str, addresses) -> dict:
    """Each address's ``(mnemonic, operands)``, from ``objdump -d`` over their range."""
    lo, hi = min(addresses), max(addresses) + 16
    out = subprocess.run(
        ["objdump", "-d", "--no-show-raw-insn", f"--start-address={hex(lo)}", f"--stop-address={hex(hi)}", binary],
        capture_output=True, text=True, check=True,
    ).stdout
    found = {}
    for line in out.splitlines():
        m = re.match(r"\s*([0-9a-f]+):\s+(\S+)\s*(.*)", line)
        if m:
            found[int(m.group(1), 16)] = (m.group(2), m.group(3))
    return found


def short(name: str) -> str:
    """A function's own name: generic arguments and paths dropped (``<A as B>::eval``: ``eval``)."""
    while True:
        stripped = re.sub(r"<[^<>]*>", "", name)
        if stripped == name:
            return name.split("::")[-1]
        name = stripped


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("profile", help="callgrind output (--dump-instr=yes --compress-pos=no --compress-strings=no)")
    ap.add_argument("binary", help="the profiled binary, with line tables")
    ap.add_argument("--function", required=True, help="the compiled function, by the end of its name (aba_avx2)")
    ap.add_argument("--within", required=True, help="the inlined function whose lines are charged (aba_t)")
    ap.add_argument("--calls", type=int, default=1, help="divide by this (the function's call count)")
    ap.add_argument("--line", help="list the chains under this line of --within instead (aba.rs:80)")
    ap.add_argument("--top", type=int, default=30)
    ap.add_argument("--mix", action="store_true", help="count the instructions by kind instead")
    ap.add_argument("--kind", help="charge only the instructions of this kind (fma, mul, add, shuffle, ...)")
    args = ap.parse_args()
    counts = costs(args.profile, args.function)
    if not counts:
        raise SystemExit(f"inline_profile: no instructions of a function ending in {args.function!r} in {args.profile}")
    if args.mix or args.kind:
        ops = mnemonics(args.binary, counts)
        kinds = {a: kind(*ops.get(a, ("?", ""))) for a in counts}
        if args.mix:
            by_kind: collections.Counter = collections.Counter()
            for a, c in counts.items():
                by_kind[kinds[a]] += c
            total = sum(by_kind.values())
            print(f"{total / args.calls:.0f} instructions per call of {args.function}")
            for k, c in by_kind.most_common():
                print(f"{c / args.calls:8.0f} {100 * c / total:5.1f}%  {k}")
            return
        counts = collections.Counter({a: c for a, c in counts.items() if kinds[a].split(" (")[0] == args.kind})
        if not counts:
            raise SystemExit(f"inline_profile: no {args.kind!r} instructions in {args.function!r}")
    frames = chains(args.binary, sorted(counts))
    charged: collections.Counter = collections.Counter()
    for address, c in counts.items():
        ch = frames.get(address, [])
        inside = [k for k, (name, _) in enumerate(ch) if short(name) == args.within]
        if not inside:
            charged["(outside " + args.within + ") " + (ch[-1][1] if ch else "?")] += c
            continue
        k = inside[0]
        if args.line:
            if ch[k][1] == args.line:
                charged[" < ".join(loc for _, loc in ch[: k + 1])] += c
        else:
            callee = short(ch[k - 1][0]) if k > 0 else ""
            charged[f"{ch[k][1]} {callee}"] += c
    total = sum(counts.values())
    print(f"{total / args.calls:.0f} instructions per call of {args.function}")
    for key, c in charged.most_common(args.top):
        print(f"{c / args.calls:8.0f} {100 * c / total:5.1f}%  {key}")


if __name__ == "__main__":
    main()
