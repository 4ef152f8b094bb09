#!/usr/bin/env python3
"""Regenerate what is made from the firmware's message table (firmware/logic/msg_table.h).

The firmware ELF carries the table as text (note .note.gyrocart.msgs, msg_desc.c).
From it this script writes
  host/gyrocart/data/messages.desc   the copy the host package builds its codecs from;
  docs/protocol.md                   the blocks between
                                         <!-- generated: NAME (firmware/tools/protocol_doc.py) -->
                                         <!-- end generated -->
                                     NAME "types" (the message types) or a layout's name
                                     (its fields: offset, size, type, meaning).

    protocol_doc.py [--elf ELF]            rewrite both (`make docs`)
    protocol_doc.py [--elf ELF] --check    exit 1 if either differs from what it would write
A test (tests/gyrocart/protocol/test_msg_table.py) checks the committed files are current.
Run with the package's environment (.venv: gyrocart, pyelftools).
"""

import argparse
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "host"))
from gyrocart.protocol import msgdesc  # noqa: E402

ELF = os.path.join(ROOT, "firmware", "build", "gyrocart.elf")
DOC = os.path.join(ROOT, "docs", "protocol.md")
BEGIN = "<!-- generated: %s (firmware/tools/protocol_doc.py) -->"
END = "<!-- end generated -->"
TYPE_NAMES = {"U8": "u8", "U16": "u16", "U32": "u32", "I16": "i16"}


def type_text(f):
    if f.type == "STR":
        return "string, <= %d chars + NUL" % (f.count - 1)
    t = TYPE_NAMES[f.type]
    return t if f.count == 1 else "%s x %d" % (t, f.count)


def field_cell(f):
    """The field and, unless it is one byte, its type: "state", "uptime u32"."""
    return f.name if f.type in ("U8", "STR") and f.count == 1 or f.type == "STR" else "%s %s" % (f.name, type_text(f))


def meaning(f, desc):
    doc = f.doc.replace("{version}", str(desc.version))
    return "%s; %s" % (type_text(f), doc) if f.type == "STR" else doc


def payload_text(msg):
    """A request's payload in one cell: none, "id u8", "(id u8, value u16) x N (1..31)"."""
    lay = msg.request
    fixed = ", ".join("%s %s" % (f.name, type_text(f)) for f in lay.fields)
    if lay.entry:
        e = ", ".join("%s %s" % (f.name, type_text(f)) for f in lay.entry)
        e = ("(%s)" % e if len(lay.entry) > 1 else e) + " x N (%d..%d)" % (msg.nmin, msg.nmax)
        fixed = ", ".join(filter(None, (fixed, e)))
    return fixed or "none"


def types_block(desc):
    rows = ["| TYPE   | message | payload of the request | reply |",
            "|--------|---------|------------------------|-------|"]
    for m in desc.messages.values():
        if m.request is not None:
            rows.append("| `0x%02X` | `%s` | %s | `0x%02X` %s |" % (m.type, m.name, payload_text(m),
                                                               m.type | 0x80, m.reply.name))
        else:
            rows.append("| `0x%02X` | `%s` | - | unsolicited: %s |" % (m.type, m.name, m.reply.name))
    return "\n".join(rows)


def layout_block(lay, desc):
    rows = ["| offset | size | field | meaning |",
            "|--------|------|-------|---------|"]
    for f in lay.fields:
        rows.append("| %d | %d | %s | %s |" % (f.offset, f.size, field_cell(f), meaning(f, desc)))
    for f in lay.entry:
        rows.append("| %d+%dk | %d | %s | %s (entry k) |" % (lay.size + f.offset, lay.entry_size, f.size,
                                                            field_cell(f), meaning(f, desc)))
    start, sizes = str(lay.size), []
    for f, n in zip(lay.strings, "nmpq"):
        rows.append("| %s | %s | %s | %s |" % ("+".join([start] + sizes), n, field_cell(f), meaning(f, desc)))
        sizes.append(n)
    return "\n".join(rows)


def blocks(desc):
    out = {"types": types_block(desc)}
    out.update((name, layout_block(lay, desc)) for name, lay in desc.layouts.items())
    return out


def render(text, desc):
    """text with every generated block rewritten; SystemExit for an unknown block name."""
    made = blocks(desc)
    pat = re.compile(re.escape(BEGIN).replace("%s", r"(\w+)") + r"\n.*?" + re.escape(END), re.S)

    def sub(m):
        name = m.group(1)
        if name not in made:
            raise SystemExit("docs/protocol.md: generated block %r: no such layout" % name)
        return "%s\n%s\n%s" % (BEGIN % name, made[name], END)
    return pat.sub(sub, text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elf", default=ELF)
    ap.add_argument("--doc", default=DOC)
    ap.add_argument("--desc", default=str(msgdesc.PACKAGED))
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args(argv)
    try:
        text = msgdesc.text_from_elf(a.elf)
    except Exception as exc:            # InputFileError: a one-line message
        raise SystemExit("protocol_doc: %s" % exc)
    desc = msgdesc.parse(text)
    with open(a.doc, encoding="utf-8") as f:
        doc = f.read()
    new_doc = render(doc, desc)
    old_desc = open(a.desc, encoding="ascii").read() if os.path.exists(a.desc) else None
    if a.check:
        stale = [p for p, old, new in ((a.desc, old_desc, text), (a.doc, doc, new_doc)) if old != new]
        if stale:
            print("stale (run `make docs`): %s" % ", ".join(stale), file=sys.stderr)
            return 1
        return 0
    with open(a.desc, "w", encoding="ascii") as f:
        f.write(text)
    with open(a.doc, "w", encoding="utf-8") as f:
        f.write(new_doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
