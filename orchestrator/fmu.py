"""One FMI 2.0 or FMI 3.0 co-simulation instance: the one place where dobsim calls into an FMU.

Every call goes through :meth:`Instance.call` (or, in the stepping loop, through the same
status check on pre-bound functions): a status above Warning raises, through
:meth:`Instance.fault`, an :class:`FMUError` naming the component, the function, the status and
the FMU's last log lines.

An FMU is unpacked, and its library loaded, once per process per file content (sha256 of the
archive): every instance of it is created and freed on that one library, so a long session (a
loop of ``simulate()`` calls) does not map a new copy per run (:func:`unpacked`). A library is
never unloaded (unloading a Python FMU's library crashes the host at the next garbage
collection). An FMU with canBeInstantiatedOnlyOncePerProcess gets one unpacked copy per instance
alive at the same time (each copy is a library of its own), reused once that instance is freed.
The copies live in an ASCII-only folder (component names are Unicode in SSP; some FMUs cannot
handle a resource path that is not ASCII), removed when the process exits
(:func:`remove_unpacked`). :func:`open_instance` picks :class:`Instance2`
(FMI 2.0) or :class:`Instance3` (FMI 3.0) by the FMU's fmiVersion: siblings over the base
:class:`Instance`, with the same methods.
"""
from __future__ import annotations

import atexit
import collections
import ctypes
import hashlib
import os
import re
import shutil
import sys
import tempfile
import threading
import types
from pathlib import Path

import fmpy
import numpy as np
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Discard, fmi2Error,
                       fmi2Fatal, fmi2FMUstate, fmi2LastSuccessfulTime, fmi2OK, fmi2Pending, fmi2Terminated, fmi2True,
                       fmi2Warning, calloc, free)

from fmpy.fmi3 import FMU3Slave, fmi3FMUState

from dobsim.orchestrator import archive, clocks
from dobsim.orchestrator.problems import SSPError
from dobsim.errors import FMUError  # noqa: F401 (raised here)

STATUS = {fmi2OK: "fmi2OK", fmi2Warning: "fmi2Warning", fmi2Discard: "fmi2Discard",
          fmi2Error: "fmi2Error", fmi2Fatal: "fmi2Fatal", fmi2Pending: "fmi2Pending"}
C_TYPES = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Enumeration": ctypes.c_int,
           "Boolean": ctypes.c_int}
SETTERS = {"Real": "fmi2SetReal", "Integer": "fmi2SetInteger", "Enumeration": "fmi2SetInteger",
           "Boolean": "fmi2SetBoolean", "String": "fmi2SetString"}
GETTERS = {k: v.replace("Set", "Get") for k, v in SETTERS.items()}
# FMI 3.0: one C type per declared type; fmi3Boolean is C99 bool, Enumeration values are Int64
C3_TYPES = {"Float64": ctypes.c_double, "Float32": ctypes.c_float, "Boolean": ctypes.c_bool,
            "Enumeration": ctypes.c_int64,
            **{f"{u}Int{n}": getattr(ctypes, f"c_{u.lower()}int{n}") for u in ("", "U") for n in (8, 16, 32, 64)}}
PYTHON = {"Real": float, "Boolean": bool, "String": str, "Integer": int, "Enumeration": int, "Binary": bytes}
# FMI 3.0 has no Enumeration get/set functions: enumeration values go through the Int64 ones (2.2.6.1)
FUNCTION_TYPE3 = {"Enumeration": "Int64"}

# fmpy's function table per (fmpy class, loaded library), built once (function_table) where fmpy
# builds it with inspect.signature for every new instance; libraries stay loaded
_FUNCTIONS = {}
_RESTYPES = {int: ctypes.c_int, bytes: ctypes.c_char_p}


def function_table(fmpy_class, dll):
    """fmpy's ctypes function table for ``fmpy_class`` on the loaded library ``dll``, as fmpy's
    ``_loadFunctions`` builds it (every ``fmi2*``/``fmi3*`` method of the class, its annotations
    as the argument and result types; a union's first member), read from the annotations
    directly: ``inspect.signature`` took 1-2 ms a library. None when an annotation is not a
    type (fmpy's own builder then runs).

    Parameters
    ----------
    fmpy_class : type
        fmpy's class (FMU2Slave, FMU2Model, FMU3Slave, FMU3Model).
    dll : ctypes.CDLL
        The FMU's library.

    Returns
    -------
    dict of str to ctypes function, or None

    Raises
    ------
    AttributeError
        The library does not export one of the functions (as fmpy's builder).
    """
    prefix = "fmi2" if fmpy_class.__name__.startswith("FMU2") else "fmi3"
    methods = {}
    for klass in reversed(fmpy_class.__mro__):  # inherited first: a subclass's method wins
        methods.update((k, v) for k, v in vars(klass).items() if k.startswith(prefix) and callable(v))
    table = {}
    for name in sorted(methods):  # inspect.getmembers's order
        hints = dict(getattr(methods[name], "__annotations__", {}))
        restype = hints.pop("return", "")
        if any(isinstance(h, str) for h in hints.values()) or isinstance(restype, str):
            return None  # postponed or missing annotations: not what this reads
        c_fun = getattr(dll, name)
        c_fun.argnames = list(hints)
        c_fun.argtypes = [h.__args__[0] if isinstance(h, types.UnionType) else h for h in hints.values()]
        c_fun.restype = _RESTYPES.get(restype, restype)
        table[name] = c_fun
    return table


def loaded_once(fmpy_class):
    """An fmpy FMU class (FMU2Slave, FMU2Model, ...) whose ctypes function table is built once per
    loaded library (:func:`function_table`) and shared by its instances (read-only after it is built).

    Parameters
    ----------
    fmpy_class : type
        fmpy's class; the subclass keeps its name, from which fmpy's table builder takes the FMI
        version prefix.

    Returns
    -------
    type
    """
    def _loadFunctions(self):
        key = (fmpy_class, self.dll._handle)
        if key not in _FUNCTIONS:
            table = function_table(fmpy_class, self.dll)
            if table is None:
                fmpy_class._loadFunctions(self)
                table = self._functions
            _FUNCTIONS[key] = table
        self._functions = _FUNCTIONS[key]
    return type(fmpy_class.__name__, (fmpy_class,), {"_loadFunctions": _loadFunctions, "__module__": __name__})


def _tail(log):
    """The last three log messages for a fault's text, each on one line: a message's lines before
    a traceback in it (a component's error message puts the error and where it was raised on its
    first line, the traceback below it), the last line of a bare Python traceback."""
    heads = []
    for message in log[-3:]:
        lines = [ln.strip() for ln in message.splitlines() if ln.strip()]
        cut = next((i for i, ln in enumerate(lines) if ln.startswith("Traceback (")), len(lines))
        head = lines[:cut] or lines[-1:]
        if head:
            heads.append(" ".join(head))
    return " | ".join(heads)


# --- FMUs unpacked and loaded once per process ------------------------------------------------
_UNPACKED = {}  # sha256 of the archive -> {"folders": [Path], "busy": set of Path}
# (real path, size, mtime_ns, inode) -> sha256: an unchanged file is not read again; the most
# recent only (an FMU in an .ssp is extracted to a new path at every run)
_HASHES = collections.OrderedDict()
_HASHES_KEPT = 256
_CACHE = {"dir": None}
_LOCK = threading.Lock()
# pythonfmu (0.7) FMI 2.0 instances terminated and parked for reuse through fmi2Reset:
# (unpacked folder, instance name) -> [(component, callbacks, sink)]. pythonfmu runs the FMU's
# module again at every fmi2Instantiate and keeps what it made (about 10 KiB per instance, never
# freed); fmi2Reset makes a fresh slave object from the class it has, and leaks nothing.
_PARKED = {}


def _sha256(path):
    st = os.stat(path)
    key = (os.path.realpath(path), st.st_size, st.st_mtime_ns, st.st_ino)
    with _LOCK:
        digest = _HASHES.get(key)
    if digest is None:
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        digest = h.hexdigest()
    with _LOCK:
        _HASHES[key] = digest
        _HASHES.move_to_end(key)
        while len(_HASHES) > _HASHES_KEPT:
            _HASHES.popitem(last=False)
    return digest


def unpacked(fmu, once=False):
    """The folder holding ``fmu`` unpacked, shared by every instance of the same archive content
    in this process (its library is loaded from there once); release it with :func:`release`.

    Parameters
    ----------
    fmu : FmuModel
        The FMU (its ``path`` is read and hashed).
    once : bool, optional
        The library allows one instance at a time (canBeInstantiatedOnlyOncePerProcess): a copy
        that no live instance uses, unpacked anew when every copy is in use.

    Returns
    -------
    pathlib.Path
        The unpacked FMU.

    Raises
    ------
    SSPError
        The archive cannot be read or unpacked safely.
    """
    digest = _sha256(fmu.path)
    with _LOCK:
        if _CACHE["dir"] is None:
            _CACHE["dir"] = Path(tempfile.mkdtemp(prefix="dobsim_fmus_"))
        entry = _UNPACKED.setdefault(digest, {"folders": [], "busy": set()})
        free = [f for f in entry["folders"] if f not in entry["busy"]] if once else entry["folders"][:1]
        if free:
            folder = free[0]
        else:
            folder = archive.safe_extract(fmu.path, _CACHE["dir"] / f"{digest[:20]}-{len(entry['folders'])}",
                                          fmu.label, keep=_this_platform(fmu))
            entry["folders"].append(folder)
        if once:
            entry["busy"].add(folder)
        return folder


# binaries/<folder> of a platform: FMI 2.0's names (2.0.4 section 2.1.2) and FMI 3.0's
# <arch>-<os> tuples (3.0 section 2.5.1.1)
_PLATFORM_FOLDER = re.compile(r"(win|linux|darwin)(32|64)|[a-z0-9_]+-(windows|linux|darwin)")


def _this_platform(fmu):
    """The ``keep`` of :func:`archive.safe_extract` that leaves out the binaries of the other
    platforms (their folders are made, empty: a missing platform's message lists them); any
    other folder of ``binaries`` (a library an FMU loads from beside its own) is kept."""
    platform = fmpy.platform_tuple if fmu.fmi_version.startswith("3.") else fmpy.platform

    def keep(name):
        parts = name.split("/", 2)
        return (parts[0] != "binaries" or len(parts) < 3 or parts[1] == platform
                or not _PLATFORM_FOLDER.fullmatch(parts[1]))
    return keep


def release(folder):
    """Let another instance of a canBeInstantiatedOnlyOncePerProcess FMU use ``folder`` (its
    instance is freed).

    Parameters
    ----------
    folder : pathlib.Path
        As :func:`unpacked` returned it.
    """
    with _LOCK:
        for entry in _UNPACKED.values():
            entry["busy"].discard(folder)


@atexit.register
def remove_unpacked():
    """Remove this process's unpacked FMUs (at exit; ``dobsim`` calls it before ``os._exit``).
    The libraries stay loaded; an FMU used after this is unpacked again."""
    with _LOCK:
        if _CACHE["dir"] is not None:
            shutil.rmtree(_CACHE["dir"], ignore_errors=True)
        _CACHE["dir"] = None
        _UNPACKED.clear()
        _PARKED.clear()  # their instances stay allocated: the process is ending


def maps_note(message=""):
    """`` (this process holds N memory maps; vm.max_map_count is M)`` when the process is within
    1,000 maps of the limit (a library then fails to load for want of maps) and ``message`` does
    not say so already, else ``""``."""
    if "max_map_count" in message:
        return ""
    try:
        with open("/proc/self/maps", "rb") as f:
            used = sum(1 for _ in f)
        with open("/proc/sys/vm/max_map_count") as f:
            limit = int(f.read())
    except (OSError, ValueError):
        return ""
    if used < limit - 1000:
        return ""
    return f" (this process holds {used} memory maps; vm.max_map_count is {limit}: out of memory maps)"


class Port:
    """Variables of one type read or written together: value references and a value buffer.

    ``values`` is a numpy view of the ctypes buffer (FMI 2.0: float64 for Real, int32 otherwise;
    FMI 3.0: the declared type's C type); String and Binary ports keep a Python list (of str,
    of bytes), Binary with ``sizes`` beside the buffer of pointers. FMI 3.0 reads and
    writes an array whole, under one value reference: the buffer holds every element of each
    array a variable belongs to, ``pos[i]`` is where ``variables[i]`` sits in it (None when the
    variables are the buffer, in order), and ``fill`` gives the values of the elements that are
    in the buffer but not among ``variables`` (an array input wired element by element).

    Parameters
    ----------
    type_ : str
        The kind of value (Real, Integer, Enumeration, Boolean, String).
    variables : sequence of Variable
        The variables (FMI 3.0: of one declared type).
    fmi3 : bool, optional
        Lay the buffer out for FMI 3.0 get/set functions.
    fill : sequence of (Variable, value), optional
        FMI 3.0: values of the other elements of the arrays of ``variables``.
    """

    def __init__(self, type_, variables, fmi3=False, fill=()):
        self.type, self.variables, self.n = type_, list(variables), len(variables)
        self.fmi_type = self.variables[0].fmi_type if self.variables else type_
        self.pos = None
        if not fmi3:
            vrs, total = [v.vr for v in self.variables], self.n
        else:
            vrs = list(dict.fromkeys(v.vr for v in self.variables))
            offset, total = {}, 0
            for v in self.variables:
                if v.vr not in offset:
                    offset[v.vr], total = total, total + v.size
            pos = [offset[v.vr] + v.index for v in self.variables]
            if pos != list(range(total)):
                self.pos = np.array(pos, dtype=np.intp)
        self.nvr, self.total = len(vrs), total
        self.vr = (ctypes.c_uint * self.nvr)(*vrs)
        if type_ == "String":
            self.values = [""] * total
            self.buffer = (ctypes.c_char_p * total)()
        elif type_ == "Binary":
            self.values = [b""] * total
            self.buffer = (ctypes.POINTER(ctypes.c_ubyte) * total)()
            self.sizes = (ctypes.c_size_t * total)()
            self.keep = []  # the buffers the pointers of the last set point into
        else:
            self.buffer = ((C3_TYPES[self.fmi_type] if fmi3 else C_TYPES[type_]) * total)()
            self.values = np.ctypeslib.as_array(self.buffer) if total else np.zeros(0)
        for v, value in fill:
            self.values[offset[v.vr] + v.index] = value


class FmuState:
    """Saving and restoring an instance's FMU state, serialized, over the version's state
    functions (``STATE``: type, byte and function names) and the call choke point (``call``)."""

    def get_state(self):
        """The instance's serialized FMU state (bytes).

        Returns
        -------
        bytes
            The serialized state.

        Raises
        ------
        FMUError
            The FMU cannot get and serialize its state, or a state call failed.
        """
        m, f = self.fmu_model, self.STATE
        if not (m.can_get_set_state and m.can_serialize_state):
            raise FMUError(f"component {self.name!r} cannot save its state (canGetAndSetFMUstate / "
                           "canSerializeFMUstate is false)")
        state = f["type"]()
        self.call(f["get"], ctypes.byref(state))
        size = ctypes.c_size_t()
        self.call(f["size"], state, ctypes.byref(size))
        data = (f["byte"] * size.value)()
        self.call(f["serialize"], state, data, size)
        self.call(f["free"], ctypes.byref(state))
        return bytes(data)

    def set_state(self, data):
        """Restore a serialized FMU state (as :meth:`get_state` returns it).

        Parameters
        ----------
        data : bytes
            The serialized state.

        Raises
        ------
        FMUError
            The FMU returned a status above fmi2Warning.
        """
        f = self.STATE
        state = f["type"]()
        buf = (f["byte"] * len(data)).from_buffer_copy(data)
        self.call(f["deserialize"], buf, len(data), ctypes.byref(state))
        self.call(f["set"], state)
        self.call(f["free"], ctypes.byref(state))


class Instance(FmuState):
    """What an FMI 2.0 and an FMI 3.0 co-simulation instance share: the unpacked FMU and its loaded
    library, the log, the one call choke point (:meth:`call`, :meth:`fault`), ports, single values
    and the FMU state. :class:`Instance2` and :class:`Instance3` are the two versions.

    Parameters
    ----------
    name : str
        The component (instance) name, passed to the FMU's instantiate function.
    fmu : FmuModel
    folder : Path, optional
        Unused: the FMU is unpacked once per process (:func:`unpacked`); kept for callers of
        earlier releases.
    """
    # each version sets: fmi3 (bool), SLAVE (fmpy's slave class), PLATFORM (binaries folder), STATE
    # (its FMU-state functions), instantiate/enter_initialization/exit_initialization/do_step/free,
    # and _function/_values (the get/set function of a port and its arguments)

    def __init__(self, name, fmu, folder=None):
        self.name, self.fmu_model = name, fmu
        # error-level messages so far; a C int64 so that the compiled kernel reads it per doStep
        self.log, self.errors_logged = [], ctypes.c_int64(0)
        self.alive = self.fatal = False
        self.ended_at = None  # FMI 3.0: the FMU completed a step and asked to end there [s]
        cs = getattr(fmu.md, "coSimulation", None)
        self.dir = unpacked(fmu, once=bool(getattr(cs, "canBeInstantiatedOnlyOncePerProcess", False)))
        self._held = True  # the unpacked copy, until freed (a fatal instance keeps it)
        try:
            self.slave = self.SLAVE(guid=fmu.guid, unzipDirectory=str(self.dir),
                                    modelIdentifier=fmu.model_identifier, instanceName=name)
        except Exception as err:  # fmpy: "Cannot find shared library", OSError from dlopen
            why = str(err).splitlines()[0]
            if "Cannot find shared library" in why:
                has = sorted(p.name for p in (self.dir / "binaries").glob("*") if p.is_dir())
                why = (f"no binaries/{self.PLATFORM}/{fmu.model_identifier}{fmpy.sharedLibraryExtension} "
                       "for this platform; the FMU has "
                       + (f"binaries for {', '.join(has)}" if has else "no binaries"))
            self.release()
            raise SSPError(f"component {name!r}: cannot load the binary of {fmu.label}: {why}{maps_note(why)}") from None
        self._fn = self.slave._functions
        self.c = None

    def release(self):
        """Give the unpacked copy back (an instance freed, or never instantiated)."""
        if self._held:
            self._held = False
            release(self.dir)

    @property
    def library(self):
        """The loaded FMU library (a ctypes CDLL), for the compiled kernel's function pointers."""
        return self.slave.dll

    @property
    def handle(self):
        """The fmi2Component / fmi3Instance as an int (0 before instantiation), for compiled callers."""
        return int(self.c or 0)

    @property
    def error_counter(self):
        """Address of the C int64 counting the error-level messages logged (read by compiled callers)."""
        return ctypes.addressof(self.errors_logged)

    def addresses(self, names):
        """Addresses of the named FMI functions in the FMU's library (0: not exported), as a tuple."""
        fns = [getattr(self.slave.dll, name, None) for name in names]
        return tuple(0 if fn is None else ctypes.cast(fn, ctypes.c_void_p).value for fn in fns)

    def fault(self, what, status):
        """Raise the :class:`FMUError` of a failed call (the choke point of every failure).

        Parameters
        ----------
        what : str
            The call as the message names it, e.g. ``"fmi2DoStep(t=1, h=0.001)"``.
        status : int or str
            The status it returned (a name or a text such as ``"earlyReturn at t=..."``).

        Raises
        ------
        FMUError
            Always; fmi2Fatal / fmi3Fatal also marks the instance fatal (nothing is called after it).
        """
        self.fatal = self.fatal or status == fmi2Fatal
        tail = _tail(self.log)
        name = STATUS.get(status, status) if isinstance(status, int) else status
        if isinstance(name, str) and self.fmi3:
            name = name.replace("fmi2", "fmi3")
        raise FMUError(f"component {self.name!r}: {what} returned {name}" + (f": {tail}" if tail else ""))

    def port(self, type_, variables, fill=()):
        """A :class:`Port` laid out for this instance's FMI version.

        Parameters
        ----------
        type_ : str
            The kind of value.
        variables : sequence of Variable
            The variables read or written together.
        fill : sequence of (Variable, value), optional
            FMI 3.0: values of the arrays' other elements.

        Returns
        -------
        Port
        """
        return Port(type_, variables, self.fmi3, fill)

    def call(self, fname, *args, what=None):
        """Call an FMI function on this instance; raise FMUError on a status above fmi2Warning.

        Parameters
        ----------
        fname : str
            Name of the FMI 2.0 function, e.g. ``"fmi2SetReal"``.
        *args
            Its arguments after the instance pointer (ctypes values).
        what : str, optional
            The call as named in the error (default: ``fname``).

        Returns
        -------
        int
            The fmi2Status (fmi2OK or fmi2Warning).

        Raises
        ------
        FMUError
            The FMU returned a status above fmi2Warning.
        """
        status = self._fn[fname](self.c, *args)
        if status > fmi2Warning:
            self.fault(what or fname, status)
        return status

    # --- values ---------------------------------------------------------------------------
    def write(self, port):
        """Set a port's variables from ``port.values`` (FMI 3.0: whole arrays).

        Parameters
        ----------
        port : Port
            The variables (value references) and their values.

        Raises
        ------
        FMUError
            The FMU returned a status above fmi2Warning.
        """
        if port.n:
            if port.type == "String":
                port.buffer[:] = [s.encode() for s in port.values]
            elif port.type == "Binary":
                port.keep = [ctypes.create_string_buffer(b, len(b)) for b in port.values]
                for i, b in enumerate(port.keep):
                    port.buffer[i] = ctypes.cast(b, ctypes.POINTER(ctypes.c_ubyte))
                    port.sizes[i] = len(port.values[i])
            self.call(self._function("Set", port), *self._values(port))

    def read(self, port):
        """Get a port's variables into ``port.values`` (FMI 3.0: whole arrays).

        Parameters
        ----------
        port : Port
            The variables; their values are written into ``port.values``.

        Raises
        ------
        FMUError
            The FMU returned a status above fmi2Warning.
        """
        if port.n:
            self.call(self._function("Get", port), *self._values(port))
            if port.type == "String":
                port.values[:] = [(b or b"").decode(errors="replace") for b in port.buffer]
            elif port.type == "Binary":
                port.values[:] = [ctypes.string_at(b, n) if n else b"" for b, n in zip(port.buffer, port.sizes)]

    def set_value(self, var, value):
        """Set one variable (a parameter, an input or a start value) of any type.

        Parameters
        ----------
        var : orchestrator.fmumodel.Variable
            The variable (its type selects the fmi2Set function).
        value : float, int, bool or str
            The value, converted to the variable's type.

        Raises
        ------
        SSPError
            An Integer or Enumeration variable given a non-integral value.
        FMUError
            The FMU refused the value.
        """
        port = self.port(var.type, [var])
        port.values[0] = self.typed_value(var, value)
        self.write(port)

    def get_value(self, var):
        """Get one variable of any type.

        Parameters
        ----------
        var : orchestrator.fmumodel.Variable
            The variable.

        Returns
        -------
        float, int, bool or str
            Its value, as the Python type of its FMI type.

        Raises
        ------
        FMUError
            The FMU returned a status above fmi2Warning.
        """
        port = self.port(var.type, [var])
        self.read(port)
        return PYTHON[var.type](port.values[0])

    def typed_value(self, var, value):
        """``value`` (a number, or a start value's text) as the Python type of ``var``.

        Parameters
        ----------
        var : orchestrator.fmumodel.Variable
        value : float, int, bool or str

        Returns
        -------
        float, int, bool or str

        Raises
        ------
        SSPError
            A non-integral value for an Integer or Enumeration.
        """
        if var.type in ("Integer", "Enumeration") and isinstance(value, float) and not value.is_integer():
            raise SSPError(f"component {self.name!r}: {var.name!r} is an {var.type}, got {value!r}")
        if var.type == "Boolean" and isinstance(value, str):
            return value in ("true", "1")
        if var.type == "Binary":  # a start value is hex text (FMI 3.0 2.4.7.6)
            return bytes.fromhex(value) if isinstance(value, str) else bytes(value)
        return PYTHON[var.type](int(value) if var.type in ("Integer", "Enumeration") else value)


class Instance2(Instance):
    """An FMI 2.0 co-simulation slave of ``fmu`` (an :class:`~dobsim.orchestrator.fmumodel.FmuModel`).

    Parameters
    ----------
    name : str
        The component (instance) name, passed to fmi2Instantiate.
    fmu : FmuModel
    folder : Path, optional
        Unused (the FMU is unpacked once per process).
    """

    fmi3, SLAVE, PLATFORM = False, loaded_once(FMU2Slave), fmpy.platform

    STATE = dict(type=fmi2FMUstate, get="fmi2GetFMUstate", set="fmi2SetFMUstate", free="fmi2FreeFMUstate",
                 size="fmi2SerializedFMUstateSize", serialize="fmi2SerializeFMUstate",
                 deserialize="fmi2DeSerializeFMUstate", byte=ctypes.c_char)

    def __init__(self, name, fmu, folder=None):
        super().__init__(name, fmu, folder)
        # the logger calls the instance in sink[0]: a parked instance is reused by another object
        self._sink = [self]
        sink = self._sink

        def logger(env, instance, status, category, message):
            if sink[0] is not None:
                sink[0]._logger(env, instance, status, category, message)
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # pythonfmu's marker file: such an instance is parked at free and reset for the next
        self._park = (self.dir / "resources" / "slavemodule.txt").is_file()

    def _reuse(self):
        """A parked instance of this FMU copy and name, reset (True), or False."""
        with _LOCK:
            parked = _PARKED.get((self.dir, self.name))
            if not parked:
                return False
            c, callbacks, sink = parked.pop()
        sink[0] = self
        if self._fn["fmi2Reset"](c) > fmi2Warning:
            sink[0] = None
            self._fn["fmi2FreeInstance"](c)
            return False
        self._callbacks, self._sink = callbacks, sink
        self.slave.component, self.slave.callbacks = c, callbacks
        return True

    def _function(self, verb, port):
        """The name of the FMI function that gets ("Get") or sets ("Set") a port's values."""
        return (SETTERS if verb == "Set" else GETTERS)[port.type]

    def _values(self, port):
        """The arguments after the instance of that function: value references, count, values."""
        return port.vr, port.n, port.buffer

    def _logger(self, env, instance, status, category, message):
        self.log.append(message.decode(errors="replace") if message else "")
        self.errors_logged.value += status >= fmi2Error

    # --- life cycle -----------------------------------------------------------------------
    def instantiate(self, start, stop=None):
        """fmi2Instantiate (no visible UI, logging on) and fmi2SetupExperiment.

        Parameters
        ----------
        start : float
            Start time [s].
        stop : float, optional
            Stop time [s]; None leaves it undefined.

        Raises
        ------
        FMUError
            fmi2Instantiate returned NULL, or fmi2SetupExperiment failed.
        """
        saved_path = list(sys.path)  # Python FMUs prepend their resources to sys.path: undo
        try:
            if not (self._park and self._reuse()):
                self.slave.instantiate(callbacks=self._callbacks, loggingOn=True)
        except Exception:
            tail = _tail(self.log)
            raise FMUError(f"component {self.name!r}: fmi2Instantiate returned NULL (GUID "
                           f"{self.fmu_model.guid}, modelIdentifier {self.fmu_model.model_identifier})"
                           + (f": {tail}" if tail else "") + maps_note(tail)) from None
        finally:
            sys.path[:] = saved_path
        self.c, self.alive = self.slave.component, True
        stop_defined = stop is not None
        self.call("fmi2SetupExperiment", 0, 0.0, float(start), int(stop_defined),
                  float(stop) if stop_defined else 0.0)

    def enter_initialization(self):
        """fmi2EnterInitializationMode.

        Raises
        ------
        FMUError
            The FMU returned a status above fmi2Warning.
        """
        self.call("fmi2EnterInitializationMode")

    def exit_initialization(self):
        """fmi2ExitInitializationMode.

        Raises
        ------
        FMUError
            The FMU returned a status above fmi2Warning.
        """
        self.call("fmi2ExitInitializationMode")

    def do_step(self, t, h):
        """fmi2DoStep(t, h). Returns False when the FMU ended the simulation (fmi2Discard with
        fmi2GetBooleanStatus(fmi2Terminated) true), True after a normal step.

        An end that the FMU explains with an error-level log message is a fault: pythonfmu
        reports every failed step as fmi2Discard with fmi2Terminated true.

        Parameters
        ----------
        t : float
            Current communication point [s].
        h : float
            Communication step size [s].

        Returns
        -------
        bool
            True after a normal step, False when the FMU ended the simulation.

        Raises
        ------
        FMUError
            Any other status above fmi2Warning.
        """
        errors_before = self.errors_logged.value
        status = self._fn["fmi2DoStep"](self.c, t, h, fmi2True)
        if status <= fmi2Warning:
            return True
        if status == fmi2Discard and self.errors_logged.value == errors_before:
            flag, last = ctypes.c_int(0), ctypes.c_double(t)
            if self._fn["fmi2GetBooleanStatus"](self.c, fmi2Terminated, ctypes.byref(flag)) == fmi2OK and flag.value:
                # it may have got to the step's end first (fmi2LastSuccessfulTime = t + h): its
                # outputs there are valid, and the macro step finishes as for FMI 3.0's
                # terminateSimulation (FMPy and fmusim record that last sample too)
                get_last = self._fn.get("fmi2GetRealStatus")
                if (get_last is not None and get_last(self.c, fmi2LastSuccessfulTime, ctypes.byref(last)) == fmi2OK
                        and last.value >= t + h * (1 - 1e-9)):
                    self.ended_at = t + h
                    return True
                return False
        self.fault(f"fmi2DoStep(t={t:.9g}, h={h:g})", status)

    def free(self):
        """fmi2Terminate and fmi2FreeInstance (nothing after fmi2Fatal, as FMI 2.0 requires).
        A pythonfmu instance is parked after fmi2Terminate instead, and the next instance of the
        same FMU and name reuses it through fmi2Reset (pythonfmu leaks at every fmi2Instantiate).
        The library stays loaded: unloading a Python FMU's library while objects of its types
        survive crashes the host at the next garbage collection."""
        if self.alive and not self.fatal:
            self.alive = False
            # a failed FMU may refuse; it is freed all the same
            if self._fn["fmi2Terminate"](self.c) <= fmi2Warning and self._park:
                self._sink[0] = None  # parked: fmi2Reset makes it new for the next instance
                with _LOCK:
                    _PARKED.setdefault((self.dir, self.name), []).append((self.c, self._callbacks, self._sink))
            else:
                self._fn["fmi2FreeInstance"](self.c)
        if not self.alive:
            self.release()


class ArrayValues3:
    """Single values of an FMI 3.0 instance, array elements included (a base of :class:`Instance3`,
    before :class:`Instance`). An array has one value reference and is set and got whole: setting
    one element sets its array with the values set so far, starting from its start values (ports
    kept per value reference in ``_arrays``, which the instance starts empty)."""

    def _array(self, var):
        """(Port of var's whole array, the port's values so far)."""
        if var.vr not in self._arrays:
            elements = [v for v in self.fmu_model.variables if v.vr == var.vr and v.array == var.array]
            port = self.port(var.type, elements)
            for k, v in enumerate(elements):
                port.values[k] = self.typed_value(v, v.start if v.start is not None else 0)
            self._arrays[var.vr] = port
        return self._arrays[var.vr]

    def set_value(self, var, value):
        """Set one variable or one array element (its array is set whole).

        Parameters
        ----------
        var : orchestrator.fmumodel.Variable
            The variable or element.
        value : float, int, bool or str
            The value, converted to the variable's type.

        Raises
        ------
        SSPError
            An Integer or Enumeration variable given a non-integral value.
        FMUError
            The FMU refused the value.
        """
        if not var.shape:
            super().set_value(var, value)
            return
        port = self._array(var)
        port.values[var.index] = self.typed_value(var, value)
        self.write(port)

    def get_value(self, var):
        """Get one variable or one array element.

        Parameters
        ----------
        var : orchestrator.fmumodel.Variable
            The variable or element.

        Returns
        -------
        float, int, bool or str
            Its value.

        Raises
        ------
        FMUError
            The FMU returned a status above fmi3Warning.
        """
        port = self.port(var.type, [v for v in self.fmu_model.variables if v.vr == var.vr and v.array == var.array])
        self.read(port)
        return PYTHON[var.type](port.values[var.index])


class Instance3(ArrayValues3, Instance):
    """An FMI 3.0 co-simulation instance (fmi3InstantiateCoSimulation), with the methods of
    :class:`Instance2`.

    Event Mode is used when the FMU has it (``hasEventMode``): after initialization and after
    every step that returns ``eventHandlingNeeded``, the instance enters Event Mode, calls
    fmi3UpdateDiscreteStates until no discrete state needs another update, and returns to Step
    Mode (FMI 3.0 4.2.3 and 4.2.5). Early return is allowed when the FMU says it may return early
    (``mightReturnEarlyFromDoStep``): :meth:`do_step` then continues the step from the
    ``lastSuccessfulTime`` it returned at (after the event it returned for) until the
    communication point, so the master's fixed grid holds. An array is set and got whole
    (FMI 3.0 has one value reference per array; :class:`ArrayValues3`).

    Parameters
    ----------
    name : str
        The component (instance) name, passed to fmi3InstantiateCoSimulation.
    fmu : FmuModel
    folder : Path, optional
        Unused (the FMU is unpacked once per process).
    """
    fmi3, SLAVE, PLATFORM = True, loaded_once(FMU3Slave), fmpy.platform_tuple
    STATE = dict(type=fmi3FMUState, get="fmi3GetFMUState", set="fmi3SetFMUState", free="fmi3FreeFMUState",
                 size="fmi3SerializedFMUStateSize", serialize="fmi3SerializeFMUState",
                 deserialize="fmi3DeserializeFMUState", byte=ctypes.c_ubyte)

    def __init__(self, name, fmu, folder=None):
        super().__init__(name, fmu, folder)
        self._arrays = {}  # vr -> the port of an array set element by element (ArrayValues3)
        cs = fmu.md.coSimulation
        self.event_mode = bool(cs.hasEventMode)
        self.early_return_allowed = bool(cs.mightReturnEarlyFromDoStep)
        self.events = 0  # Event Mode entries after a step
        # FMI 3.0 clocks (orchestrator/clocks.py sets output_clocks): the output clocks read in
        # every Event Mode, and those found active since the master last handed them on
        self.output_clocks, self.clocks_ticked = [], []

    def _logger3(self, env, status, category, message):
        self.log.append(message.decode(errors="replace") if message else "")
        self.errors_logged.value += status >= fmi2Error

    def instantiate(self, start, stop=None):
        """fmi3InstantiateCoSimulation (no visible UI, logging on; Event Mode and early return as
        the FMU offers them, the intermediate-update callback a no-op).

        Parameters
        ----------
        start : float
            Start time [s], given at fmi3EnterInitializationMode.
        stop : float, optional
            Stop time [s]; None leaves it undefined.

        Raises
        ------
        FMUError
            fmi3InstantiateCoSimulation returned NULL.
        """
        saved_path = list(sys.path)
        try:
            self.slave.instantiate(loggingOn=True, logMessage=self._logger3, eventModeUsed=self.event_mode,
                                   earlyReturnAllowed=self.early_return_allowed,
                                   intermediateUpdate=self._intermediate_update if self.early_return_allowed else None)
        except Exception:
            tail = _tail(self.log)
            raise FMUError(f"component {self.name!r}: fmi3InstantiateCoSimulation returned NULL (instantiationToken "
                           f"{self.fmu_model.guid}, modelIdentifier {self.fmu_model.model_identifier})"
                           + (f": {tail}" if tail else "") + maps_note(tail)) from None
        finally:
            sys.path[:] = saved_path
        self.c, self.alive = self.slave.component, True
        self._start, self._stop = float(start), stop

    def enter_initialization(self):
        """fmi3EnterInitializationMode with the start (and stop) time.

        Raises
        ------
        FMUError
            The FMU returned a status above fmi3Warning.
        """
        defined = self._stop is not None
        self.call("fmi3EnterInitializationMode", False, 0.0, self._start, defined,
                  float(self._stop) if defined else 0.0)

    def exit_initialization(self):
        """fmi3ExitInitializationMode, then (with Event Mode, where the FMU now is) the discrete-state
        iteration and fmi3EnterStepMode.

        Raises
        ------
        FMUError
            The FMU returned a status above fmi3Warning, or asked to end during initialization.
        """
        self.call("fmi3ExitInitializationMode")
        if self.event_mode and self._update_discrete_states(self._start, entered=True):
            self.fault("fmi3UpdateDiscreteStates after initialization", "terminateSimulation")

    @staticmethod
    def _intermediate_update(env, time, variableSetRequested, variableGetAllowed, stepFinished,
                             canReturnEarly, earlyReturnRequested, lastSuccessfulTime):
        """fmi3IntermediateUpdateCallback: nothing to exchange mid-step, no early return asked."""
        earlyReturnRequested[0] = False

    def _update_discrete_states(self, t, entered=False):
        """Event Mode at t (FMI 3.0 4.2.5): fmi3EnterEventMode unless ``entered``, fmi3UpdateDiscreteStates
        until discreteStatesNeedUpdate is false, fmi3EnterStepMode. True when the FMU asked to end."""
        if not entered:
            self.call("fmi3EnterEventMode", what=f"fmi3EnterEventMode(t={t:.9g})")
        # output clocks: active from the clocked partition's evaluation (before the update, which
        # deactivates every clock) or raised by the update itself: read both
        self.clocks_ticked += clocks.get_clocks(self, self.output_clocks)
        again, terminate = ctypes.c_bool(True), ctypes.c_bool(False)
        flags = [ctypes.c_bool() for _ in range(3)]
        next_time = ctypes.c_double()
        for _ in range(10000):  # a bound: an FMU that never settles is a fault, not a hang
            self.call("fmi3UpdateDiscreteStates", ctypes.byref(again), ctypes.byref(terminate),
                      *map(ctypes.byref, flags), ctypes.byref(next_time), what=f"fmi3UpdateDiscreteStates(t={t:.9g})")
            self.clocks_ticked += clocks.get_clocks(self, self.output_clocks)
            if terminate.value:
                return True
            if not again.value:
                break
        else:
            self.fault(f"fmi3UpdateDiscreteStates(t={t:.9g})", "discreteStatesNeedUpdate after 10000 iterations")
        self.call("fmi3EnterStepMode", what=f"fmi3EnterStepMode(t={t:.9g})")
        return False

    def clock_event(self, t, inputs):
        """Event Mode at t for ticks of input clocks (FMI 3.0 2.2.8): fmi3EnterEventMode,
        fmi3SetClock of ``inputs`` (which runs their clocked partitions), the discrete-state
        iteration with the output clocks read into :attr:`clocks_ticked`, fmi3EnterStepMode.

        Parameters
        ----------
        t : float
            The time of the ticks [s] (a communication point).
        inputs : sequence of int
            Value references of the input clocks that tick.

        Returns
        -------
        bool
            True when the FMU asked to end the simulation.

        Raises
        ------
        FMUError
            The FMU returned a status above fmi3Warning.
        """
        self.call("fmi3EnterEventMode", what=f"fmi3EnterEventMode(t={t:.9g})")
        clocks.set_clocks(self, list(inputs))
        return self._update_discrete_states(t, entered=True)

    def do_step(self, t, h):
        """fmi3DoStep(t, h). True after a completed step, False when the FMU ended the
        simulation without completing it (fmi3Discard with terminateSimulation true and no
        error-level log message). A completed step with terminateSimulation true (fmi3OK or
        fmi3Warning) returns True and sets :attr:`ended_at` to t + h: the FMU's outputs there
        are valid, and it asks that the simulation end there.

        Parameters
        ----------
        t : float
            Current communication point [s].
        h : float
            Communication step size [s].

        Returns
        -------
        bool
            True after a completed step, False when the FMU ended the simulation at t.

        Raises
        ------
        FMUError
            A status above fmi3Warning (pythonfmu3 reports a failed step as fmi3Discard with
            terminateSimulation true and an error-level log message), or an early return.
        """
        end, now, size = t + h, t, h  # h itself first: (t + h) - t is not always h
        while True:
            errors_before = self.errors_logged.value
            event, terminate, early = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool()
            last = ctypes.c_double()
            status = self._fn["fmi3DoStep"](self.c, now, size, True, ctypes.byref(event), ctypes.byref(terminate),
                                            ctypes.byref(early), ctypes.byref(last))
            quiet = self.errors_logged.value == errors_before
            if status > fmi2Warning or (terminate.value and not quiet):
                if status == fmi2Discard and terminate.value and quiet:
                    return False
                self.fault(f"fmi3DoStep(t={now:.9g}, h={size:g})", status)
            if early.value and not (self.early_return_allowed and now < last.value < end):
                self.early_return(now, size, last.value)
            reached = last.value if early.value else end
            if event.value and self.event_mode and not terminate.value:
                self.events += 1
                terminate.value = self._update_discrete_states(reached)
            if terminate.value:  # it completed the (shortened) step and asks to end there
                self.ended_at = end if reached == end else reached
                return True
            if reached == end:
                return True
            now, size = reached, end - reached  # an early return: the rest of the step from where it stopped

    def early_return(self, t, h, last):
        """Raise the fault of an fmi3DoStep(t, h) that returned early at ``last``.

        Parameters
        ----------
        t, h : float
            The step's communication point and size [s].
        last : float
            Its lastSuccessfulTime [s].

        Raises
        ------
        FMUError
            Always: early return not allowed (mightReturnEarlyFromDoStep is false), or not inside
            the step.
        """
        why = "which was not allowed" if not self.early_return_allowed else f"outside the step ({t:.9g}, {t + h:.9g})"
        self.fault(f"fmi3DoStep(t={t:.9g}, h={h:g})", f"earlyReturn at t={last:.9g}, {why}")

    def free(self):
        """fmi3Terminate and fmi3FreeInstance (nothing after fmi3Fatal)."""
        if self.alive and not self.fatal:
            self.alive = False
            self._fn["fmi3Terminate"](self.c)
            self._fn["fmi3FreeInstance"](self.c)
        if not self.alive:
            self.release()

    def _function(self, verb, port):
        return f"fmi3{verb}{FUNCTION_TYPE3.get(port.fmi_type, port.fmi_type)}"

    def _values(self, port):
        if port.type == "Binary":
            return port.vr, port.nvr, port.sizes, port.buffer, port.total
        return port.vr, port.nvr, port.buffer, port.total


def open_instance(name, fmu, folder=None):
    """The instance class of ``fmu``'s FMI version, loaded.

    Parameters
    ----------
    name : str
        The component (instance) name.
    fmu : FmuModel
    folder : Path, optional
        Unused (the FMU is unpacked once per process); kept for callers of earlier releases.

    Returns
    -------
    Instance2 or Instance3
    """
    return (Instance3 if fmu.fmi_version.startswith("3.") else Instance2)(name, fmu, folder)
