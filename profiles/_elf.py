"""The names an ELF object file needs from outside (its undefined symbols): the machine-code
cache (`profiles._machine_code`) resolves each before it loads the object, because LLVM's
loader aborts the whole process on a symbol it cannot find instead of raising."""

from __future__ import annotations

import struct

_SHT_SYMTAB = 2
_SHN_UNDEF = 0


def undefined_symbols(obj: bytes) -> list[str]:
    """The undefined global and weak symbols of a 64-bit little-endian ELF relocatable object.

    Raises
    ------
    ValueError
        When `obj` is not such an object (another platform's format, or damaged).
    """
    if obj[:4] != b"\x7fELF" or obj[4] != 2 or obj[5] != 1:  # ELFCLASS64, ELFDATA2LSB
        raise ValueError("not a 64-bit little-endian ELF object")
    try:
        shoff, = struct.unpack_from("<Q", obj, 0x28)
        shentsize, shnum = struct.unpack_from("<HH", obj, 0x3A)
        sections = [struct.unpack_from("<IIQQQQIIQQ", obj, shoff + i * shentsize) for i in range(shnum)]
        names: list[str] = []
        for _name, kind, _flags, _addr, offset, size, link, _info, _align, entsize in sections:
            if kind != _SHT_SYMTAB:
                continue
            strtab = sections[link]
            strings = obj[strtab[4]:strtab[4] + strtab[5]]
            for pos in range(offset, offset + size, entsize or 24):
                st_name, st_info, _other, st_shndx = struct.unpack_from("<IBBH", obj, pos)
                if st_shndx == _SHN_UNDEF and st_name and (st_info >> 4) in (1, 2):  # GLOBAL, WEAK
                    names.append(strings[st_name:strings.index(b"\0", st_name)].decode())
        return names
    except (struct.error, IndexError, UnicodeDecodeError) as exc:
        raise ValueError(f"damaged ELF object ({exc})") from None
