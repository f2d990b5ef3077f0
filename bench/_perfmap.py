"""Name numba's compiled code for ``perf``: a ``/tmp/perf-<pid>.map`` of musclesim's functions.

numba's code lives in JIT memory, which ``perf`` shows as bare addresses. ``perf`` reads symbol
names for such memory from ``/tmp/perf-<pid>.map`` (lines ``START SIZE NAME``, hexadecimal). The
functions' names and sizes are in the ELF objects of numba's disk cache (``*.nbc`` files, which hold
the object code numba loads); their addresses in this process come from numba's JIT engine. Code
compiled in memory (not cached: the small plugin callbacks) is named from its LLVM module.
"""

from __future__ import annotations

import gc
import struct
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "musclesim"


def elf_functions(data: bytes) -> list[tuple[str, int]]:
    """(name, size in bytes) of every function symbol with a size in an ELF64 little-endian object."""
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        raise ValueError("not an ELF64 little-endian object")
    shoff, = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", data, 0x3A)
    # section header: name, type, flags, addr, offset, size, link, info, addralign, entsize
    secs = [struct.unpack_from("<IIQQQQIIQQ", data, shoff + i * shentsize) for i in range(shnum)]
    out = []
    for sh in secs:
        if sh[1] != 2:  # SHT_SYMTAB
            continue
        strtab_off = secs[sh[6]][4]
        for k in range(sh[5] // sh[9]):
            st_name, st_info, _other, _shndx, _value, st_size = struct.unpack_from("<IBBHQQ", data, sh[4] + k * sh[9])
            if st_info & 0xF == 2 and st_size:  # STT_FUNC
                s0 = strtab_off + st_name
                out.append((data[s0:data.index(b"\0", s0)].decode(), st_size))
    return out


def cached_objects(root: Path = PACKAGE):
    """The ELF objects inside numba's cache files of the sources under ``root`` (``__pycache__``
    beside them, or under ``NUMBA_CACHE_DIR``; one ``.nbc`` may hold several)."""
    from musclesim.muscles.jitcache import cache_dir

    folders = sorted({cache_dir(src) for src in root.rglob("*.py")})
    for path in sorted(p for folder in folders if folder.is_dir() for p in folder.glob("*.nbc")):
        data = path.read_bytes()
        i = data.find(b"\x7fELF")
        while i >= 0:
            yield data[i:]
            i = data.find(b"\x7fELF", i + 4)


def symbols() -> dict[int, tuple[int, str]]:
    """address -> (size, symbol) of musclesim's numba functions loaded in this process."""
    from numba.core.ccallback import CFunc
    from numba.core.registry import CPUDispatcher, cpu_target

    engine = cpu_target.target_context.codegen()._engine
    out: dict[int, tuple[int, str]] = {}
    for obj in cached_objects():
        try:
            funcs = elf_functions(obj)
        except (ValueError, struct.error, IndexError):
            continue
        for name, size in funcs:
            addr = engine.get_function_address(name)
            if addr:
                out[addr] = (size, name)
    for obj in gc.get_objects():  # code compiled in memory this process: sizes from the gaps
        lib = getattr(obj, "_library", None) if isinstance(obj, CFunc) else None
        libs = [lib] if lib is not None else (
            [ov.library for ov in obj.overloads.values()] if isinstance(obj, CPUDispatcher) else [])
        for lib in libs:
            try:
                names = [f.name for f in lib._final_module.functions if not f.is_declaration]
            except Exception:  # a library loaded from the cache keeps no module: named above
                continue
            for name in names:
                addr = lib.get_pointer_to_function(name)
                if addr and addr not in out:
                    out[addr] = (0, name)
    addrs = sorted(out)
    for i, a in enumerate(addrs):
        if out[a][0] == 0:
            out[a] = (min(addrs[i + 1] - a, 1 << 16) if i + 1 < len(addrs) else 4096, out[a][1])
    return out


def write(pid: int) -> Path:
    """Write ``/tmp/perf-<pid>.map`` for this process (``pid``: its id)."""
    path = Path(f"/tmp/perf-{pid}.map")
    with path.open("w") as f:
        for a, (size, name) in sorted(symbols().items()):
            f.write(f"{a:x} {size:x} {name}\n")
    return path


def short_name(symbol: str) -> str | None:
    """``muscles.huxley_transport._special_cell`` for numba's mangled name of a musclesim function
    (``cfunc.`` wrappers keep their prefix); None for anything else."""
    prefix = ""
    if symbol.startswith("cfunc."):
        prefix, symbol = "cfunc ", symbol[len("cfunc."):]
    if not symbol.startswith("_ZN"):
        return None
    i, parts = 3, []
    while i < len(symbol) and symbol[i].isdigit():
        j = i
        while symbol[j].isdigit():
            j += 1
        n = int(symbol[i:j])
        parts.append(symbol[j:j + n])
        i = j + n
    if not parts or parts[0] != "musclesim":
        return None
    return prefix + ".".join(parts[1:])
