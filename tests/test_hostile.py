"""Faults, signals and hostile archives, tried from the outside as a user or an attacker would:
`dobsim` in a subprocess, judged by its exit status, its one-line message and the files it
leaves. The broken inputs are made here from real built archives (nothing binary committed)."""
import io
import json
import os
import re
import signal
import struct
import subprocess
import sys
import time
import warnings
import zipfile

import pytest
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader

from cfmu.system import make_ssp
from dobsim.orchestrator.results import read_csv


def dobsim(*args, env=None, timeout=300):
    return subprocess.run([sys.executable, "-m", "dobsim", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, env={**os.environ, **(env or {})})


def start(*args, tmpdir):
    return subprocess.Popen([sys.executable, "-m", "dobsim", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, "TMPDIR": str(tmpdir)})


def one_error_line(proc):
    lines = [ln for ln in proc.stderr.splitlines() if not ln.startswith("warning: ")]
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in proc.stderr, proc.stderr
    return lines[0]


def rewrite(src, dst, edits=None, drop=(), extra=()):
    """Copy a zip, with entries edited (name -> fn(bytes)), dropped or added."""
    edits = edits or {}
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            if item.filename in drop:
                continue
            data = zin.read(item.filename)
            zout.writestr(item, edits[item.filename](data) if item.filename in edits else data)
        for name, data in extra:
            zout.writestr(name, data)
    return dst


def last_times(out):
    """Last simulation time in results.csv and in results.mcap (indexed read)."""
    rows = (out / "results.csv").read_text().splitlines()
    with open(out / "results.mcap", "rb") as f:
        reader = make_reader(f)
        t_mcap = max(json.loads(m.data)["time"] for _, _, m in reader.iter_messages())
    return float(rows[-1].split(",")[0]), t_mcap, len(rows) - 1


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_stops_the_run_cleanly(built, tmp_path, sig, code):
    work = tmp_path / "tmp"
    work.mkdir()
    out = tmp_path / "out"
    p = start("run", built / "ssp" / "oadp" / "oadp.ssp", "--out", out, "-q", tmpdir=work)
    deadline = time.monotonic() + 120
    while not (out / "results.csv").exists() or (out / "results.csv").stat().st_size < 20000:
        assert time.monotonic() < deadline and p.poll() is None, p.communicate()
        time.sleep(0.2)
    p.send_signal(sig)
    _, err = p.communicate(timeout=120)
    assert p.returncode == code
    assert "Traceback" not in err
    assert re.search(rf"{sig.name}: oadp: interrupted at t=[\d.]+; (\d+) rows kept in .*results.csv", err), err
    t_csv, t_mcap, rows = last_times(out)  # the MCAP has its footer: the indexed reader reads it
    assert t_csv == t_mcap and f"; {rows} rows kept" in err
    assert list(work.iterdir()) == []  # the work folder is gone


def test_sigkill_loses_at_most_the_last_second(built, tmp_path):
    out = tmp_path / "out"
    files = [out / "results.csv", out / "results.mcap"]
    p = start("run", built / "ssp" / "oadp" / "oadp.ssp", "--out", out, "-q", tmpdir=tmp_path)
    deadline = time.monotonic() + 120
    while not files[0].exists() or files[0].stat().st_size < 20000:
        assert time.monotonic() < deadline and p.poll() is None
        time.sleep(0.2)
    sizes, t0 = [], time.monotonic()  # rows reach both files at least once a second
    while time.monotonic() - t0 < 4.0:
        sizes.append((time.monotonic(), [f.stat().st_size for f in files]))
        time.sleep(0.1)
    p.kill()
    p.wait()
    for j, f in enumerate(files):
        grew = [t for (t, n), (_, m) in zip(sizes, sizes[1:]) if m[j] > n[j]]
        gaps = [b - a for a, b in zip([t0] + grew, grew + [sizes[-1][0]])]
        assert max(gaps) < 2.0, f"{f.name} grew only after {max(gaps):.2f} s"  # 1 s plus scheduling slack
    text = files[0].read_text()
    # each block is one write(2), but a SIGKILL inside it may cut it at a page: only the last
    # line can be partial, and read_csv leaves it out with a warning
    rows = text.splitlines()
    cut = not text.endswith("\n")
    whole = rows[:-1] if cut else rows
    assert all(len(r.split(",")) == len(rows[0].split(",")) for r in whole)
    t_csv = [float(r.split(",")[0]) for r in whole[1:]]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert list(read_csv(files[0]).time) == t_csv
    assert [str(w.message) for w in caught] == (
        [f"{files[0]}: the last line is cut (the run was killed while writing it); it is left out"]
        if cut else [])
    data = files[1].read_bytes()
    end = 8  # no footer, and the kill may cut the last record: read the whole records
    while end + 9 <= len(data) and end + 9 + (n := struct.unpack_from("<Q", data, end + 1)[0]) <= len(data):
        end += 9 + n
    times = []
    with pytest.raises(EndOfFile):
        for r in StreamReader(io.BytesIO(data[:end]), skip_magic=False).records:
            if isinstance(r, Message):
                times.append((r.channel_id, json.loads(r.data)["time"]))
    # the files are written one after the other, so the kill may fall between them: the MCAP
    # holds the CSV's rows, up to the CSV's last block at most
    times = [t for c, t in times if c == times[0][0]]  # one channel: one message per row
    assert times and times == t_csv[:len(times)]


def test_a_second_run_on_the_same_folder_is_refused_while_the_first_runs(built, tmp_path):
    out = tmp_path / "out"
    p = start("run", built / "ssp" / "oadp" / "oadp.ssp", "--out", out, "-q", tmpdir=tmp_path)
    try:
        deadline = time.monotonic() + 120
        while not (out / "results.csv").exists():
            assert time.monotonic() < deadline and p.poll() is None
            time.sleep(0.2)
        second = dobsim("run", built / "ssp" / "example" / "msd_pd.ssp", "--out", out, "--force", "-q")
        assert second.returncode == 2
        assert "another dobsim run is writing there" in one_error_line(second)
    finally:
        p.send_signal(signal.SIGTERM)
        p.communicate(timeout=120)
    # once the first has finished, a run replaces its results (as simulate() does)
    again = dobsim("run", built / "ssp" / "example" / "msd_pd.ssp", "--out", out, "-q", "--stop", "0.1")
    assert again.returncode == 0, again.stderr
    assert len((out / "results.csv").read_text().splitlines()) == 102


def test_a_unicode_component_name_runs(example_built, tmp_path):
    def rename(data):
        return data.replace(b'"plant"', '"Anlage ü"'.encode())
    ssp = rewrite(example_built / "ssp" / "example" / "msd_pd.ssp", tmp_path / "u.ssp",
                  {"SystemStructure.ssd": rename})
    proc = dobsim("run", ssp, "--out", tmp_path / "out", "-q", "--stop", "0.1")
    assert proc.returncode == 0, proc.stderr
    assert "Anlage ü.x" in (tmp_path / "out" / "results.csv").read_text(encoding="utf-8").splitlines()[0]


def test_infinite_outputs_stop_the_run_whatever_the_limit(example_built, tmp_path):
    # k < 0 with a huge initial position: the plant's position overflows to inf
    proc = dobsim("run", example_built / "ssp" / "example" / "msd_pd.ssp", "--out", tmp_path / "out", "-q",
                  "--divergence-limit", "inf", "--param", "plant.k=-1e300", "--param", "plant.x0=1e300")
    assert proc.returncode == 1
    assert re.search(r"error: msd_pd: diverged at t=[\d.e-]+: \S+ = (-?inf|nan) is not finite", proc.stderr), proc.stderr


def test_zip_entries_beyond_the_size_limit_are_refused_before_extraction(example_built, tmp_path):
    ssp = rewrite(example_built / "ssp" / "example" / "msd_pd.ssp", tmp_path / "bomb.ssp",
                  extra=[("resources/padding.bin", b"\0" * (4 << 20))])
    env = {"DOBSIM_MAX_ENTRY_BYTES": str(1 << 20)}
    for cmd in (("run", ssp, "-q", "--out", tmp_path / "o"), ("check", "--static", ssp)):
        proc = dobsim(*cmd, env=env)
        assert proc.returncode in (1, 2), proc.stderr
        text = proc.stderr if cmd[0] == "run" else proc.stdout
        assert 'entry "resources/padding.bin": 4194304 bytes uncompressed, more than the per-entry limit' in text
        assert "Traceback" not in proc.stderr


def test_full_disk_keeps_whole_rows_and_says_how_many(example_built, tmp_path):
    mnt = tmp_path / "small"
    mnt.mkdir()
    script = (f"mount -t tmpfs -o size=256k tmpfs {mnt} || exit 99; {sys.executable} -m dobsim run "
              f"{example_built / 'ssp' / 'example' / 'msd_pd.ssp'} --out {mnt / 'out'} -q; "
              f"tail -1 {mnt}/out/results.csv > {tmp_path}/tail.txt")
    proc = subprocess.run(["unshare", "-m", "sh", "-c", script], capture_output=True, text=True, timeout=300)
    if proc.returncode == 99:
        pytest.skip(f"no tmpfs mount here: {proc.stderr.strip()}")
    assert "Traceback" not in proc.stderr and "unclosed file" not in proc.stderr, proc.stderr
    assert re.search(r"error: msd_pd: cannot write \S+results\.(csv|mcap): No space left on device", proc.stderr)
    assert re.search(r"\n\d+ rows up to the fault kept in", proc.stderr)
    last = (tmp_path / "tail.txt").read_text().strip()
    assert len(last.split(",")) == 7  # a whole row


def test_xml_with_a_doctype_is_refused_in_one_line(example_built, tmp_path):
    def doctype(data):
        return data.replace(b"<ssd:SystemStructureDescription",
                            b'<!DOCTYPE x [<!ENTITY e SYSTEM "file:///etc/passwd">]>\n<ssd:SystemStructureDescription', 1)
    ssp = rewrite(example_built / "ssp" / "example" / "msd_pd.ssp", tmp_path / "xxe.ssp", {"SystemStructure.ssd": doctype})
    line = one_error_line(dobsim("run", ssp, "-q", "--out", tmp_path / "o"))
    assert "SystemStructure.ssd: declares a DOCTYPE" in line and "DTDs and entities are not allowed" in line
    check = dobsim("check", "--static", ssp)
    assert check.returncode == 1 and "declares a DOCTYPE" in check.stdout


def test_an_fmu_without_a_binary_for_this_platform_is_named(example_built, tmp_path):
    fmu = tmp_path / "PdController.fmu"
    rewrite(example_built / "fmus" / "PdController.fmu", fmu, drop=("binaries/linux64/PdController.so",))
    ssp = rewrite(example_built / "ssp" / "example" / "msd_pd.ssp", tmp_path / "nobin.ssp",
                  {"resources/PdController.fmu": lambda _: fmu.read_bytes()})
    line = one_error_line(dobsim("run", ssp, "-q", "--out", tmp_path / "o"))
    assert "component 'controller': cannot load the binary of" in line and "PdController.fmu" in line


def test_a_guid_mismatch_is_named(c_fmus, tmp_path):
    fmu = rewrite(c_fmus["Gain"], tmp_path / "Gain.fmu", {
        "modelDescription.xml": lambda d: re.sub(rb'guid="[^"]*"', b'guid="{not-the-guid}"', d)})
    ssp = make_ssp(tmp_path / "g.ssp", {"gain": fmu}, stop=0.01)
    proc = dobsim("run", ssp, "-q", "--out", tmp_path / "o")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert "error: g: component 'gain': fmi2Instantiate returned NULL (GUID {not-the-guid}" in proc.stderr


def test_check_names_an_input_driven_twice(example_built, tmp_path):
    def twice(data):
        return data.replace(b"</ssd:Connections>", b'<ssd:Connection startElement="reference" startConnector="y" '
                            b'endElement="controller" endConnector="x"/></ssd:Connections>')
    ssp = rewrite(example_built / "ssp" / "example" / "msd_pd.ssp", tmp_path / "twice.ssp", {"SystemStructure.ssd": twice})
    proc = dobsim("check", "--static", ssp)
    assert proc.returncode == 1 and "input controller.x is already driven by sensor.y -> controller.x" in proc.stdout


@pytest.mark.parametrize("content,expected", [
    (b"", "empty.csv: no header line; expected time and the signal names"),
    (b"time,a", "empty.csv: no header line"),  # the header itself cut by a kill
    (b"time,a\n0,1\n0.1,x\n", "empty.csv, line 3, column a: 'x' is not a number"),
    (b"time,a\n0,1\n0.1\n", "empty.csv, line 3: 1 fields, expected 2 as in the header"),
    (b"PK\x03\x04\x8f\xff", "empty.csv: not a results.csv ('utf-8' codec can't decode"),
])
def test_plot_of_a_broken_csv_is_one_line(tmp_path, content, expected):
    (tmp_path / "empty.csv").write_bytes(content)
    p = dobsim("plot", tmp_path / "empty.csv")
    assert p.returncode == 2 and expected in one_error_line(p)
    assert not (tmp_path / "empty.png").exists()


def test_plot_takes_another_tools_names_without_a_component(tmp_path):
    (tmp_path / "fmpy.csv").write_text('"time","x","v"\n0,1,0\n0.5,0.8,-0.4\n1,0.5,-0.5\n')
    p = dobsim("plot", tmp_path / "fmpy.csv")
    assert p.returncode == 0 and p.stderr == "" and (tmp_path / "fmpy.png").stat().st_size > 0


def test_plot_of_a_signal_not_recorded_names_it(example_built, tmp_path):
    out = tmp_path / "out"
    assert dobsim("run", example_built / "ssp" / "example" / "msd_pd.ssp", "--out", out, "-q", "--stop", "0.1").returncode == 0
    p = dobsim("plot", out / "results.csv", "plant.nope")
    assert p.returncode == 2
    assert one_error_line(p) == (f"error: {out / 'results.csv'}: no signal(s) plant.nope; recorded: "
                                 "reference.y, noise.y, sensor.y, plant.x, plant.v, controller.F")


# --- a hung FMU -------------------------------------------------------------------------------
T_HANG, H = 0.2, 0.001  # Hang's doStep never returns from t = 0.2: 200 steps done before it


@pytest.fixture(scope="module")
def hang_ssp(c_fmus, tmp_path_factory):
    return make_ssp(tmp_path_factory.mktemp("hang") / "hang.ssp", {"hang": c_fmus["Hang"], "gain": c_fmus["Gain"]},
                    connections=[("hang.y", "gain.u")], parameters={"hang.t_hang": T_HANG}, stop=2.0, step=H)


def every_row_before_the_hang(out, err, pattern):
    match = re.search(pattern, err)
    assert match and "Traceback" not in err, err
    table = read_csv(out / "results.csv")
    expected = [k * H for k in range(round(T_HANG / H) + 1)]  # t = 0 and the end of each step done
    assert list(table.time) == pytest.approx(expected, abs=1e-12) and len(table.time) == len(expected)
    assert list(table["hang.y"]) == pytest.approx(expected, abs=1e-12)  # Hang's y: the time its step reached
    t_csv, t_mcap, rows = last_times(out)  # the MCAP has its footer: the indexed reader reads it
    assert t_csv == t_mcap and rows == len(expected) and int(match.group(1)) == rows


@pytest.mark.parametrize("sig,code,kernel", [(signal.SIGTERM, 143, "compiled"), (signal.SIGINT, 130, "python")])
def test_a_signal_ends_a_run_whose_fmu_hangs_within_2_s_with_every_row(hang_ssp, tmp_path, sig, code, kernel):
    work, out = tmp_path / "tmp", tmp_path / "out"
    work.mkdir()
    p = start("run", hang_ssp, "--out", out, "-q", "--kernel", kernel, tmpdir=work)
    deadline = time.monotonic() + 60
    while not (out / "results.csv").exists():
        assert time.monotonic() < deadline and p.poll() is None, p.communicate()
        time.sleep(0.05)
    time.sleep(1.0)  # the 200 steps before the hang take milliseconds
    assert p.poll() is None
    t0 = time.monotonic()
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    took = time.monotonic() - t0
    assert p.returncode == code, err
    assert took < 2.0, f"{took:.2f} s from {sig.name} to the end of the process"  # the spec's 2 s
    every_row_before_the_hang(out, err, rf"{sig.name}: hang: component 'hang' did not return from fmi2DoStep "
                                        rf"at t=0.2; (\d+) rows kept in .*results.csv and .*results.mcap")
    assert list(work.iterdir()) == []  # the work folder is gone


@pytest.mark.parametrize("where,kernel", [("--step-timeout", "compiled"), ("annotation", "python")])
def test_a_step_timeout_makes_a_hung_fmu_a_fault_with_every_row(hang_ssp, tmp_path, where, kernel):
    ssp, args = hang_ssp, ["--step-timeout", "1"]
    if where == "annotation":  # dobsim's SSD annotation, beside step and divergenceLimit
        ssp, args = rewrite(hang_ssp, tmp_path / "hang.ssp", {"SystemStructure.ssd": lambda d: d.replace(
            b"<dobsim:Master ", b'<dobsim:Master stepTimeout="1" ')}), []
        assert b'stepTimeout="1"' in zipfile.ZipFile(ssp).read("SystemStructure.ssd")
    out = tmp_path / "out"
    proc = dobsim("run", ssp, "--out", out, "-q", "--kernel", kernel, *args, timeout=60)
    assert proc.returncode == 1, proc.stderr
    every_row_before_the_hang(out, proc.stderr, r"error: hang: component 'hang' did not return from fmi2DoStep "
                                                r"at t=0.2 within the step timeout of 1 s\n(\d+) rows up to the "
                                                r"fault kept in .*results.csv and .*results.mcap")


EXHAUST = r"""
import ctypes, mmap, sys, warnings
warnings.simplefilter("ignore")
from dobsim.orchestrator.fmumodel import read_fmu
from dobsim.orchestrator.fmu import open_instance
fmu, _ = read_fmu(sys.argv[1])
libc = ctypes.CDLL(None)
libc.mmap.restype = ctypes.c_void_p
libc.mmap.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_long]
libc.mprotect.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
libc.munmap.argtypes = [ctypes.c_void_p, ctypes.c_size_t]
limit = int(open("/proc/sys/vm/max_map_count").read())
n = limit - sum(1 for _ in open("/proc/self/maps"))  # more than enough pages
base = libc.mmap(None, (2 * n + 2) * 4096, 0, mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS | 0x4000, -1, 0)  # NORESERVE
readable = []
for i in range(n):  # a readable page between two inaccessible ones: two more memory maps, to the limit
    if libc.mprotect(base + (2 * i + 1) * 4096, 4096, mmap.PROT_READ) != 0:
        break
    readable.append(base + (2 * i + 1) * 4096)
for page in readable[-3:]:  # 3 maps free: too few for any library
    libc.munmap(page, 4096)
try:
    open_instance("reference", fmu).instantiate(0.0)
except Exception as err:
    print(err)
"""


@pytest.mark.parametrize("which", ["c", "dobsim"])
def test_an_fmu_that_cannot_load_for_want_of_memory_maps_says_so(c_fmus, example_built, which):
    """Issue 26: out of memory maps, the instantiation blamed a missing Python (and showed a raw
    '%s'): the message names the maps and the limit."""
    fmu = c_fmus["Gain"] if which == "c" else example_built / "fmus" / "MassSpringDamper.fmu"
    proc = subprocess.run([sys.executable, "-c", EXHAUST, str(fmu)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    message = proc.stdout.strip()
    assert "component 'reference'" in message and "memory maps" in message and "vm.max_map_count" in message, message
    assert "no usable Python" not in message and "%s" not in message, message
