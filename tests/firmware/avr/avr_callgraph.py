"""The static call graph of an AVR ELF, from its disassembly (calls and jumps by symbol).

An indirect call (ICALL / EICALL / IJMP / EIJMP) can go to any function whose address
the program takes; those are named by the gs() / pm() relocations in the objects the ELF
was linked from (e.g. `tick_init(app_tick)` loads app_tick with lo8(gs(app_tick))).  So a
function with an indirect call gets an edge to each of them; without the objects such a
graph would be incomplete, and call_graph refuses it."""

import re
import subprocess

# Division and float routines of libgcc / avr-libc.
FORBIDDEN = re.compile(r"^__(u?div|u?mod|divmod|udivmod)|[sd]f[0-9]?$|^__fix|^__float|"
                       r"^__(add|sub|mul|div|cmp|neg)[sd]f|^__fp|di3$")


INDIRECT = re.compile(r"\s(e?icall|e?ijmp)\b")
# the relocations of a function address taken for a pointer (avr-gcc's gs() and pm())
ADDRESS_TAKEN = re.compile(r"\sR_AVR_(\w+_GS|16_PM|LO8_LDI_PM|HI8_LDI_PM|HH8_LDI_PM)\s+(\w+)$")


def address_taken(objects):
    """Names of the functions whose address the objects take (their pointer relocations)."""
    names = set()
    for obj in objects:
        rel = subprocess.run(["avr-objdump", "-r", str(obj)], capture_output=True, text=True,
                             check=True).stdout
        names.update(m.group(2) for m in map(ADDRESS_TAKEN.search, rel.splitlines()) if m)
    return names


def call_graph(elf, objects=None):
    """{function: set of functions it calls or jumps to}; objects: the ELF's object files,
    needed when the ELF makes an indirect call (see the module's docstring)."""
    dis = subprocess.run(["avr-objdump", "-d", str(elf)], capture_output=True, text=True,
                         check=True).stdout
    graph, func, indirect = {}, None, set()
    for line in dis.splitlines():
        m = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if m:
            func = m.group(1)
            graph[func] = set()
            continue
        m = re.search(r"\b(r?call|r?jmp)\s+\S+\s+;\s+0x[0-9a-f]+ <([^>+]+)>", line)
        if func and m and m.group(2) != func:
            graph[func].add(m.group(2))
        elif func and INDIRECT.search(line):
            indirect.add(func)
    if indirect:
        if objects is None:
            raise ValueError("%s makes indirect calls (%s): pass its objects to resolve them"
                             % (elf, ", ".join(sorted(indirect))))
        targets = address_taken(objects) & set(graph)
        for f in indirect:
            graph[f] |= targets - {f}
    return graph


def reachable(graph, root):
    seen, todo = set(), [root]
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        todo.extend(graph.get(f, ()))
    return seen - {root}
