"""Native-host support for pythonfmu and pythonfmu3 FMUs on Linux.

pythonfmu's ``binaries/linux64/<model>.so`` calls into libpython but neither links nor
dlopens it: in a Python host (fmpy, libcosimpy) the symbols are already in the process, in
a native host (a C/C++ tool, a compliance checker) ``dlopen`` fails with
``undefined symbol: _Py_NoneStruct``. :func:`add_shim` makes the FMU self-sufficient,
without any environment variable:

1. pythonfmu's binary becomes ``<model>_pythonfmu.so``; in its place ``<model>.so`` is the
   entry library of :mod:`fmus.tooling.loader` (``c/loader.c``), which finds a Python on the
   running machine, opens its libpython, then opens pythonfmu's binary and forwards every FMI
   call to it (and reports through the FMI logger when no Python is found);
2. ``patchelf --add-needed lib<model>_pyhome.so --add-needed libpython3.X.so.1.0`` and the
   run path ``$ORIGIN`` on pythonfmu's binary: libpython's soname binds to the one the entry
   library opened (or the Python host's own), so the data symbols such as ``_Py_NoneStruct``
   resolve at load time;
3. ``lib<model>_pyhome.so`` (``c/shim.c`` and ``c/thread_state.c`` beside this module, compiled
   here with the system ``cc`` and the FMU's ``dobsim_fmu_config.h``, see
   :func:`fmus.tooling.loader.config_header`; beside the binary) defines ``Py_Initialize``. It
   comes before libpython in the binary's DT_NEEDED list, so when no Python is in the host's
   global scope the binary's call (pythonfmu initialises the interpreter itself when none is
   running) binds to it. It re-opens the loaded libpython
   with ``RTLD_GLOBAL`` (the host dlopened the FMU ``RTLD_LOCAL``, which hides libpython's
   symbols from CPython's extension modules: ``math...so: undefined symbol: PyFloat_Type``)
   and calls the real ``Py_Initialize``. In a Python host the interpreter's own symbols come
   first and the shim never runs.
4. :func:`drop_unload_hook` removes pythonfmu's redundant library destructor, which
   otherwise makes every process that loaded the FMU free memory twice at exit.
5. ``lib<model>_pyhome.so`` also keeps one Python thread state per native host thread, so an FMI call
   costs what it costs in a Python host, and lets only one of several FMUs instantiated at
   once from different threads start Python (``c/thread_state.c``).

pythonfmu3's ``binaries/x86_64-linux/<model>.so`` (FMI 3.0, built from the same C++) gets
the same five steps: the entry library speaks FMI 3.0 there (see :mod:`fmus.tooling.loader`), and
its shim also ignores pythonfmu3's own program name (``Py_SetProgramName`` in ``c/shim.c``).

The Windows binary is left untouched.
"""
from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import warnings
import zipfile
from pathlib import Path

from dobsim.fmus.tooling import loader

SHIM_SOURCES = ("shim.c", "thread_state.c")  # in loader.C_DIR; compiled with the FMU's dobsim_fmu_config.h


def python_library():
    """(directory, soname) of the running interpreter's shared libpython, or None."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None
    soname = loader.libpython_soname()
    for d in (sysconfig.get_config_var("LIBDIR"), os.path.join(sys.base_prefix, "lib")):
        if d and os.path.exists(os.path.join(d, soname)):
            return d, soname
    return None


def patchelf_executable():
    """Path of the patchelf program (the build's scripts folder, PATH, then the patchelf wheel), or None."""
    found = shutil.which("patchelf", path=os.pathsep.join([sysconfig.get_path("scripts"),
                                                             os.environ.get("PATH", "")]))
    if found:
        return found
    try:  # the PyPI wheel also ships it inside the package
        import patchelf  # noqa: F401
        cand = Path(patchelf.__file__).parent / "patchelf"
        if cand.exists():
            return str(cand)
    except ImportError:
        pass
    return None


def supported():
    """Why the shim cannot be made here (a string), or '' when it can."""
    if sys.platform != "linux" or platform.machine() not in ("x86_64", "AMD64"):
        return f"native-host shim is only made on linux64 (this is {sys.platform}/{platform.machine()})"
    if python_library() is None:
        return "this Python has no shared libpython (built without --enable-shared)"
    if shutil.which(os.environ.get("CC", "cc")) is None:
        return "no C compiler (cc) on PATH"
    if patchelf_executable() is None:
        return "patchelf not found (pip install patchelf)"
    return ""


def shim_name(model):
    """File name of the FMU's libpython shim beside its entry library."""
    return f"lib{model}_pyhome.so"


def _make_shim(model, out_path, fmi_version):
    """Compile the shim of ``model`` (FMI ``fmi_version``) to out_path; returns libpython's soname."""
    loader.compile_library(model, out_path, SHIM_SOURCES, fmi_version)
    return python_library()[1]


UNLOAD_HOOK = "_ZN12_GLOBAL__N_115onLibraryUnloadEv"  # pythonfmu's anonymous-namespace onLibraryUnload()


def drop_unload_hook(so_path):
    """Remove pythonfmu's ``onLibraryUnload`` destructor from the .so's DT_FINI_ARRAY.

    pythonfmu 0.7 (and pythonfmu3 0.3.4, same code; PySlaveInstance.cpp) keeps its
    interpreter state in a namespace-scope ``std::shared_ptr<PyState> pyState`` and also
    resets it from an ``__attribute__((destructor)) onLibraryUnload``. The library has STB_GNU_UNIQUE symbols,
    so glibc never unloads it on dlclose; at exit the static destructor (run by exit())
    destroys pyState -- and finalises Python -- first, then _dl_fini runs onLibraryUnload
    on the destroyed shared_ptr: a use-after-free that corrupts the heap and aborts native
    hosts at exit ("free(): corrupted unsorted chunks"). The static destructor already does
    everything onLibraryUnload would, so the hook is dropped by shortening DT_FINI_ARRAYSZ
    (it is the last entry). Returns True when patched, False when the layout is not the
    expected one (then nothing is changed).
    """
    import struct
    data = bytearray(Path(so_path).read_bytes())
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        return False  # not ELF64 little-endian
    shoff, = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x3A)
    secs = [struct.unpack_from("<IIQQQQIIQQ", data, shoff + i * shentsize) for i in range(shnum)]
    names_off = secs[shstrndx][4]

    def name(off, base):
        return bytes(data[base + off:data.index(b"\0", base + off)]).decode()
    by_name = {name(s[0], names_off): s for s in secs}
    if not {".symtab", ".strtab", ".fini_array", ".dynamic", ".rela.dyn"} <= by_name.keys():
        return False
    symtab, strtab = by_name[".symtab"], by_name[".strtab"]
    hook = None
    for off in range(symtab[4], symtab[4] + symtab[5], 24):
        st_name, _, _, _, st_value, _ = struct.unpack_from("<IBBHQQ", data, off)
        if st_name and name(st_name, strtab[4]) == UNLOAD_HOOK:
            hook = st_value
            break
    fini = by_name[".fini_array"]
    fini_addr, fini_size = fini[3], fini[5]
    entries = {}
    rela = by_name[".rela.dyn"]
    for off in range(rela[4], rela[4] + rela[5], 24):
        r_offset, r_info, r_addend = struct.unpack_from("<QQq", data, off)
        if fini_addr <= r_offset < fini_addr + fini_size and r_info & 0xFFFFFFFF == 8:  # RELATIVE
            entries[(r_offset - fini_addr) // 8] = r_addend
    last = fini_size // 8 - 1
    if hook is None or entries.get(last) != hook:
        return False
    dyn = by_name[".dynamic"]
    for off in range(dyn[4], dyn[4] + dyn[5], 16):
        tag, value = struct.unpack_from("<qQ", data, off)
        if tag == 28 and value == fini_size:  # DT_FINI_ARRAYSZ
            struct.pack_into("<qQ", data, off, tag, value - 8)
            Path(so_path).write_bytes(data)
            return True
    return False


FMI_VERSIONS = {"binaries/linux64": "2.0", "binaries/x86_64-linux": "3.0"}  # linux64 binaries
LINUX64_DIRS = tuple(f"{folder}/" for folder in FMI_VERSIONS)


def add_shim(fmu_path):
    """Make the FMU's linux64 binary loadable by native hosts (in place): pythonfmu's binary
    becomes ``<model>_pythonfmu.so`` (with the shim and libpython's soname in DT_NEEDED, run
    path ``$ORIGIN``), the entry library of :mod:`fmus.tooling.loader` for the FMU's FMI version
    (``linux64``: FMI 2.0, ``x86_64-linux``: FMI 3.0) takes its place as ``<model>.so``.

    Does nothing (with a warning) where it cannot be done; Python hosts work either way.
    Returns the FMU path.
    """
    fmu_path = Path(fmu_path)
    why = supported()
    if why:
        warnings.warn(f"{fmu_path.name}: {why}; the FMU loads in Python hosts only")
        return fmu_path
    with zipfile.ZipFile(fmu_path) as z:
        names = z.namelist()
        (so_name,) = [n for n in names if n.startswith(LINUX64_DIRS) and n.endswith(".so")
                      and not n.endswith(("_pyhome.so", "_pythonfmu.so"))] or [None]
        if so_name is None:
            return fmu_path
        model = Path(so_name).stem
        folder = Path(so_name).parent.as_posix()
        fmi_version = FMI_VERSIONS[folder]
        shim_entry = f"{folder}/{shim_name(model)}"
        real_entry = f"{folder}/{loader.real_name(model)}"
        if shim_entry in names:
            return fmu_path  # already done
        with tempfile.TemporaryDirectory(prefix="dobsim_shim_") as tmp:
            tmp = Path(tmp)
            so = tmp / loader.real_name(model)
            so.write_bytes(z.read(so_name))
            shim = tmp / shim_name(model)
            entry = tmp / f"{model}.so"
            try:
                soname = _make_shim(model, shim, fmi_version)
                loader.compile_loader(model, entry, fmi_version)
                if not drop_unload_hook(so):
                    warnings.warn(f"{fmu_path.name}: pythonfmu's onLibraryUnload not found in "
                                  f"{so_name}; a native host may abort at exit")
                # libpython's soname binds to the one the entry library opened
                subprocess.run([patchelf_executable(), "--add-needed", shim.name,
                                "--add-needed", soname, "--set-rpath", "$ORIGIN",
                                str(so)], check=True, capture_output=True, text=True)
            except subprocess.CalledProcessError as err:
                warnings.warn(f"{fmu_path.name}: native-host shim not made: {err.stderr.strip()}")
                return fmu_path
            added = {real_entry: so.read_bytes(), shim_entry: shim.read_bytes()}
            new = fmu_path.with_suffix(".fmu.tmp")
            _copy_replacing(z, new, so_name, entry, added)
    os.replace(new, fmu_path)
    return fmu_path


def _copy_replacing(z, new, so_name, entry, added):
    """Copy the open archive ``z`` to ``new`` with ``so_name`` holding the file ``entry``,
    followed by ``added`` ({name: bytes}, dated and permitted as ``so_name``)."""
    with zipfile.ZipFile(new, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in z.infolist():
            if item.filename != so_name:
                zout.writestr(item, z.read(item.filename))
                continue
            zout.writestr(item, entry.read_bytes())
            for name, data in added.items():
                info = zipfile.ZipInfo(name, date_time=item.date_time)
                info.external_attr = item.external_attr
                info.compress_type = zipfile.ZIP_DEFLATED
                zout.writestr(info, data)
