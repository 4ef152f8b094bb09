"""Bytes of a firmware ELF's loaded sections at a given address (pyelftools).

Flash tables (the parameter descriptions, the identity record) are in the ELF's
section contents; with a symbol's address and size (gyrocart.hil.symbols) this reads
them without a temporary file or an extra tool.
"""

from ..errors import InputFileError

SHF_ALLOC = 0x2


def section_bytes(elf, address, size):
    """`size` bytes of the loaded section that holds [address, address + size)."""
    from elftools.common.exceptions import ELFError
    from elftools.elf.elffile import ELFFile
    try:
        with open(str(elf), "rb") as f:
            try:
                ef = ELFFile(f)
                if ef.elfclass != 32 or not ef.little_endian:
                    raise InputFileError("%s: not a 32-bit little-endian ELF file" % elf)
                for sec in ef.iter_sections():
                    h = sec.header
                    if h.sh_type == "SHT_NOBITS" or not h.sh_flags & SHF_ALLOC:
                        continue
                    if h.sh_addr <= address and address + size <= h.sh_addr + h.sh_size:
                        data = sec.data()
                        start = address - h.sh_addr
                        if start + size <= len(data):
                            return data[start:start + size]
            except ELFError as exc:
                raise InputFileError("%s: not a readable ELF file: %s" % (elf, exc)) from None
    except OSError as exc:
        raise InputFileError("%s: cannot read the firmware ELF: %s (build it with `make firmware`)"
                             % (elf, exc.strerror)) from None
    raise InputFileError("%s: no loaded section holds 0x%x..0x%x" % (elf, address, address + size))
