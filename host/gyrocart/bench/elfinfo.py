"""What the benchmark needs to know about a firmware ELF, read with binutils.

- symbols(elf): {name: (address, size)} (gyrocart.hil.symbols; text addresses are flash bytes);
- footprint(elf): flash and static RAM from the section headers;
- law_ranges(elf, func, spans): the byte ranges inside `func` whose instructions come
  from the source lines of the law.  The firmware is built with avr-gcc's default
  debug format (stabs), which has line numbers but no inline records, so the law's
  inlined instructions are found by their source line: every instruction of `func`
  whose line (avr-addr2line) lies inside one of `spans` = [(file, first, last)], the
  line spans of the law's own function and of the helpers only it inlines.
"""

import re
import subprocess

# The ELF's symbol table has one reader, in the package.
from gyrocart.hil.symbols import symbols  # noqa: F401


def _run(argv):
    return subprocess.run(argv, capture_output=True, text=True, check=True).stdout


def footprint(elf):
    """Bytes of flash (.text + .data initialisers) and of static RAM (.data + .bss + .noinit)."""
    sizes = {}
    for line in _run(["avr-objdump", "-h", str(elf)]).splitlines():
        f = line.split()
        if len(f) >= 7 and f[0].isdigit():
            sizes[f[1]] = int(f[2], 16)
    return {
        "flash": sizes.get(".text", 0) + sizes.get(".data", 0),
        "static_ram": sizes.get(".data", 0) + sizes.get(".bss", 0) + sizes.get(".noinit", 0),
        "sections": sizes,
    }


def function_span(path, name):
    """(first, last) source lines of C function `name` in `path`: its definition line up
    to the first closing brace in column 0 after it."""
    lines = open(path).read().split("\n")
    pat = re.compile(r"^[A-Za-z_].*\b%s\s*\(" % re.escape(name))
    for i, l in enumerate(lines):
        if pat.match(l) and not l.rstrip().endswith(";"):
            for j in range(i + 1, len(lines)):
                if lines[j].startswith("}"):
                    return (i + 1, j + 1)
    raise LookupError("%s: no definition of %s" % (path, name))


def instructions(elf, start, size):
    """Byte addresses of the instructions in [start, start + size)."""
    out = _run(["avr-objdump", "-d", "--start-address=%#x" % start,
                "--stop-address=%#x" % (start + size), str(elf)])
    return [int(m.group(1), 16) for m in re.finditer(r"^\s+([0-9a-f]+):\t", out, re.M)]


def line_of(elf, addrs):
    """{address: (file basename, line)} from avr-addr2line."""
    out = subprocess.run(["avr-addr2line", "-e", str(elf)], input="\n".join("%#x" % a for a in addrs),
                         capture_output=True, text=True, check=True).stdout.split("\n")
    res = {}
    for a, loc in zip(addrs, out):
        m = re.match(r"^(.*):(\d+)", loc)
        res[a] = (m.group(1).split("/")[-1], int(m.group(2))) if m else (None, 0)
    return res


def law_ranges(elf, func, spans):
    """Contiguous [lo, hi) byte ranges of `func`'s instructions from the lines in spans."""
    syms = symbols(elf)
    if func not in syms or not syms[func][1]:
        raise LookupError("%s: no function %s" % (elf, func))
    start, size = syms[func]
    addrs = instructions(elf, start, size)
    loc = line_of(elf, addrs)
    ends = addrs[1:] + [start + size]
    ranges = []
    for a, end in zip(addrs, ends):
        f, ln = loc[a]
        if any(f == sf and lo <= ln <= hi for sf, lo, hi in spans):
            if ranges and ranges[-1][1] == a:
                ranges[-1][1] = end
            else:
                ranges.append([a, end])
    if not ranges:
        raise LookupError("%s: no instruction of %s comes from the law's lines %s" % (elf, func, spans))
    return [tuple(r) for r in ranges]
