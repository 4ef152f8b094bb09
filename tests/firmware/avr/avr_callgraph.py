"""The static call graph of an AVR ELF, from its disassembly (calls and jumps by symbol)."""

import re
import subprocess

# Division and float routines of libgcc / avr-libc.
FORBIDDEN = re.compile(r"^__(u?div|u?mod|divmod|udivmod)|[sd]f[0-9]?$|^__fix|^__float|"
                       r"^__(add|sub|mul|div|cmp|neg)[sd]f|^__fp|di3$")


def call_graph(elf):
    dis = subprocess.run(["avr-objdump", "-d", str(elf)], capture_output=True, text=True,
                         check=True).stdout
    graph, func = {}, None
    for line in dis.splitlines():
        m = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if m:
            func = m.group(1)
            graph[func] = set()
            continue
        m = re.search(r"\b(r?call|r?jmp)\s+\S+\s+;\s+0x[0-9a-f]+ <([^>+]+)>", line)
        if func and m and m.group(2) != func:
            graph[func].add(m.group(2))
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
