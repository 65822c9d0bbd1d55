"""The result files' writers: the compiled row text (Ryu's numbers) against its plain-Python
definition and repr, the writer thread, and dobsim's block MCAP writer against the mcap
package's reader and its Writer."""
import io
import json
import struct
import time

import numpy as np
import pytest
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Chunk, Message, MessageIndex
from mcap.stream_reader import StreamReader
from mcap.writer import MCAP0_MAGIC, Writer

from dobsim.orchestrator import mcapfile, observers, rowtext, simulate
from dobsim.orchestrator.mcapfile import McapFile
from dobsim.orchestrator.observers import BlockWriter
from dobsim.orchestrator.results import read_csv
from dobsim.orchestrator.rowtext import MessageLayout

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")

SPECIAL = [0.0, -0.0, 1.0, -1.5, 0.1, 1 / 3, 1e16, 1e-7, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
           123456789.123456789, np.nan, np.inf, -np.inf, 42.0, -7.0, 2.0 ** 53]


def block(n=400, m=12, seed=3):
    """Rows mixing random doubles over many magnitudes with the special values."""
    rng = np.random.default_rng(seed)
    data = rng.standard_normal((n, m)) * 10.0 ** rng.integers(-300, 300, (n, m))
    data.flat[:len(SPECIAL) * 3:3] = SPECIAL
    data[:, 1] = rng.integers(-2 ** 31, 2 ** 31, n)      # an Int32 column
    data[:, 2] = rng.integers(0, 2, n)                     # a Boolean column
    return np.cumsum(rng.random(n)) * 1e-3, data


CODES = b"RIB" + b"R" * 9  # block()'s columns: a Real, an Int32, a Boolean, Reals


def test_the_compiled_row_text_and_csv_lines_equal_their_definition():
    if rowtext._rowtext is None:
        pytest.skip("dobsim.orchestrator._rowtext is not built here")
    t, data = block()
    text = rowtext.row_text(t, data, CODES)
    reference = rowtext.RowText(len(t), data.shape[1] + 1, cells=rowtext._reference_row_text(t, data, CODES))
    assert text.rows() == reference.rows()
    assert [row[0] for row in reference.rows()] == [repr(v) for v in t.tolist()]   # a Real: repr
    assert [row[4] for row in reference.rows()] == [repr(v) for v in data[:, 3].tolist()]
    assert [row[2] for row in reference.rows()] == [str(int(v)) for v in data[:, 1]]       # an Int32: its digits
    assert [row[3] for row in reference.rows()] == ["1" if v else "0" for v in data[:, 2]]  # a Boolean: 1 / 0
    fast = rowtext.csv_rows(text)
    assert fast == rowtext.csv_rows(reference)
    back = np.loadtxt(io.BytesIO(fast), delimiter=",")
    np.testing.assert_array_equal(back, np.column_stack([t, data]))  # the shortest text reads back, NaN included


LAYOUT = MessageLayout(names=("x", "n", "on", 'q"1', "100%", "ü", "e"),
                       kinds=("Real", "Integer", "Boolean", "Real", "Real", "Enumeration", "Real"),
                       keys=(0, 1, 2, 3, 4, 1, 5))


def test_json_messages_are_what_json_dumps_writes():
    t, data = block()
    expected = []
    for i in range(len(t)):
        msg = {"time": float(t[i]), "x": float(data[i, 0]), "n": int(data[i, 1]), "on": bool(data[i, 2]),
               'q"1': float(data[i, 3]), "100%": float(data[i, 4]), "ü": int(data[i, 1]), "e": float(data[i, 5])}
        expected.append(json.dumps(msg).encode())
    reference = rowtext.RowText(len(t), data.shape[1] + 1, cells=rowtext._reference_row_text(t, data, CODES))
    assert rowtext.json_messages(reference, {}, LAYOUT) == expected
    text = rowtext.row_text(t, data, CODES)
    assert rowtext.json_messages(text, {}, LAYOUT) == expected   # the compiled path where built
    for source in (reference, text):  # in one buffer, as the MCAP writer takes them
        joined = rowtext.json_messages(source, {}, LAYOUT, joined=True)
        assert joined.tolist() == expected and joined.sizes().tolist() == [len(m) for m in expected]
        assert joined.rows(3, 7).tolist() == expected[3:7]


def test_each_value_is_formatted_once_for_both_files(monkeypatch):
    """A run's two writers share one BlockText: block i is formatted by the first writer that
    reaches it and dropped once the second has taken it."""
    made = []
    monkeypatch.setattr(observers, "row_text", lambda *a: made.append(a) or rowtext.row_text(*a))
    text = observers.BlockText(users=2)
    t, data = block(n=20)
    first = text.of(0, t, data, CODES)
    assert text.of(0, t, data, CODES) is first and len(made) == 1 and not text._made
    assert text.of(1, t, data, CODES) is not first and len(made) == 2


def test_ryus_float_text_is_repr():
    """The files' numbers: Ryu's shortest digits (orchestrator/_ryu.h) against CPython's own repr
    on every power of two and its neighbours (where the rounding interval is lopsided), random bit
    patterns, integers, short decimals and the times of a run."""
    if not rowtext.RYU:
        pytest.skip("dobsim.orchestrator._rowtext is not built here, or without 128-bit integers")
    rng = np.random.default_rng(7)
    pow2 = 2.0 ** np.arange(-1074, 1024)
    bits = rng.integers(0, 2 ** 63, 60000, dtype=np.int64).view(np.float64)
    short = [round(float(x), int(d)) for x, d in zip(rng.standard_normal(20000) * 10.0 ** rng.integers(-8, 20, 20000),
                                                     rng.integers(0, 12, 20000))]
    values = np.concatenate([pow2, np.nextafter(pow2, 0), np.nextafter(pow2, np.inf), bits, -bits, short,
                             np.arange(20000) * 1e-4, rng.integers(-10 ** 17, 10 ** 17, 5000).astype(float)])
    values = values[np.isfinite(values)].tolist()
    wrong = [v for v in values if rowtext._rowtext.repr_text(v) != repr(v)]
    assert not wrong, [(repr(v), rowtext._rowtext.repr_text(v)) for v in wrong[:5]]


@pytest.mark.parametrize("threaded", [True, False])
def test_a_failed_write_on_the_writer_thread_is_raised_with_the_next_block_and_at_close(threaded, monkeypatch):
    monkeypatch.setattr(observers, "THREADED", threaded)  # one core: written on the stepping thread
    written = []

    def write(times, data, strings, k):
        if k == 2:
            raise OSError(28, "No space left on device")
        written.append((k, float(data[0, 0])))

    writer = BlockWriter("test-writer", write)
    rows = np.zeros((3, 2))
    writer.put(np.arange(3.0), rows, {}, 1)
    rows[:] = 1.0  # the run reuses its buffer: the block handed over is a copy
    with pytest.raises(OSError, match="No space left on device"):
        for k in range(2, 100):  # raised by the put that meets it, or once the thread has met it
            writer.put(np.arange(3.0), rows, {}, k)
            time.sleep(0.01)
    writer.close()  # reported once
    assert written == [(1, 0.0)]
    failing = BlockWriter("test-writer", write)
    if threaded:
        failing.put(np.arange(3.0), rows, {}, 2)
        with pytest.raises(OSError, match="No space left on device"):
            failing.close()


def test_the_compiled_mcap_message_records_equal_their_definition():
    if rowtext._rowtext is None:
        pytest.skip("dobsim.orchestrator._rowtext is not built here")
    rng = np.random.default_rng(1)
    n = 300
    times = np.cumsum(rng.integers(0, 10 ** 9, n)).astype(np.uint64)
    seqs = np.arange(2 ** 32 - 5, 2 ** 32 - 5 + n)  # past 2**32: sequence is a u32
    messages = [[bytes(rng.integers(0, 256, int(rng.integers(0, 40))).astype(np.uint8)) for _ in range(n)]
                for _ in range(3)]
    fast = rowtext.mcap_messages(times, seqs, (1, 2, 7), messages)
    assert fast == rowtext._reference_mcap_messages(np.asarray(times, "<u8"), np.asarray(seqs, "<u8"), (1, 2, 7),
                                                    messages)
    joined = [rowtext.Messages.of([b"xx"] * 5 + m) for m in messages]  # offsets into a payload, not from 0
    assert rowtext.mcap_messages(times, seqs, (1, 2, 7), [m.rows(5, n + 5) for m in joined]) == fast
    with pytest.raises(ValueError, match="nondecreasing offsets into the payload"):
        rowtext._rowtext.mcap_messages(times[:2].tobytes(), seqs[:2].astype("<u8").tobytes(), (1,), (b"abc",),
                                       (np.array([0, 2, 9], np.int64),))
    records = []
    with pytest.raises(EndOfFile):  # records only: no footer
        for r in StreamReader(io.BytesIO(fast), skip_magic=True).records:
            records.append(r)
    assert [(r.channel_id, r.sequence, r.log_time, r.data) for r in records] == [
        (cid, int(seqs[i]) % 2 ** 32, int(times[i]), messages[j][i]) for i in range(n) for j, cid in enumerate((1, 2, 7))]


def test_string_fields_take_the_reference_path():
    layout = MessageLayout(names=("x", "s"), kinds=("Real", "String"), keys=(0, "c.s"))
    t, data = np.array([0.0, 0.5]), np.array([[1.0], [np.nan]])
    out = rowtext.json_messages(rowtext.row_text(t, data, b"R"), {"c.s": ['a "quoted"', "ü\n"]}, layout)
    assert out == [json.dumps({"time": 0.0, "x": 1.0, "s": 'a "quoted"'}).encode(),
                   json.dumps({"time": 0.5, "x": float("nan"), "s": "ü\n"}).encode()]


def write_both(channels, rows, chunk_bytes):
    """The same file content through McapFile and through mcap's Writer."""
    ours, theirs = io.BytesIO(), io.BytesIO()
    f = McapFile(ours, library="test", chunk_bytes=chunk_bytes)
    w = Writer(theirs, chunk_size=chunk_bytes)
    w.start(profile="", library="test")
    ids = []
    for name in channels:
        sid = f.schema(name, "jsonschema", b'{"type": "object"}')
        assert sid == w.register_schema(name, "jsonschema", b'{"type": "object"}')
        ids.append(f.channel(f"/{name}", "json", sid))
        assert ids[-1] == w.register_channel(f"/{name}", "json", sid)
    f.metadata("m", {"k": "v"})
    w.add_metadata("m", {"k": "v"})
    for times, seqs, messages in rows:
        f.rows(times, seqs, list(zip(ids, messages)))
        for i, (t, s) in enumerate(zip(times.tolist(), seqs.tolist())):
            for cid, data in zip(ids, messages):
                w.add_message(channel_id=cid, log_time=t, publish_time=t, data=data[i], sequence=s)
        w.flush()
    f.finish()
    w.finish()
    return ours.getvalue(), theirs.getvalue()


def decoded(raw):
    reader = make_reader(io.BytesIO(raw), validate_crcs=True)
    summary = reader.get_summary()
    messages = [(c.topic, m.log_time, m.publish_time, m.sequence, m.data) for _, c, m in reader.iter_messages()]
    streamed = [(r.channel_id, r.log_time, r.data) for r in StreamReader(io.BytesIO(raw), skip_magic=False).records
                if isinstance(r, Message)]
    meta = [(m.name, m.metadata) for m in reader.iter_metadata()]
    stats = summary.statistics
    return dict(messages=messages, streamed=streamed, meta=meta,
                counts=(stats.message_count, dict(stats.channel_message_counts), stats.message_start_time,
                        stats.message_end_time, stats.channel_count, stats.schema_count, stats.metadata_count),
                schemas=[(s.id, s.name, s.data) for s in summary.schemas.values()],
                channels=[(c.id, c.topic, c.schema_id) for c in summary.channels.values()],
                chunks=stats.chunk_count)


def test_mcapfile_writes_the_same_file_from_one_buffer_per_channel():
    """McapFile.rows takes each channel's messages as a list of bytes or as one rowtext.Messages
    buffer (the run's writer): the same file, byte for byte, chunks and indexes included."""
    files = []
    for joined in (False, True):
        rng = np.random.default_rng(2)
        out = io.BytesIO()
        f = McapFile(out, library="test", chunk_bytes=500)
        ids = [f.channel(f"/{name}", "json", f.schema(name, "jsonschema", b"{}")) for name in "ab"]
        seq = 0
        for n in (1, 40, 7):
            times = (np.arange(seq, seq + n) * 1000).astype(np.uint64)
            msgs = [[json.dumps({"time": int(t), "v": float(rng.random())}).encode() for t in times] for _ in ids]
            f.rows(times, np.arange(seq, seq + n),
                   list(zip(ids, [rowtext.Messages.of(m) for m in msgs] if joined else msgs)))
            seq += n
        f.finish()
        files.append(out.getvalue())
    assert files[0] == files[1] and decoded(files[1])["chunks"] > 3


@pytest.mark.parametrize("chunk_bytes", [300, 1 << 20])
def test_mcapfile_reads_back_as_mcaps_own_writer_does(chunk_bytes):
    assert mcapfile.MCAP0_MAGIC == MCAP0_MAGIC  # kept as a constant: mcap.writer is slow to import
    rng = np.random.default_rng(0)
    rows, seq = [], 0
    for n in (1, 37, 250):  # blocks of rows, as recorded() receives them
        times = (np.arange(seq, seq + n) * 1_000_000).astype(np.uint64)
        messages = [[json.dumps({"time": t * 1e-9, "v": rng.random()}).encode() * int(rng.integers(1, 4))
                     for t in times.tolist()] for _ in range(3)]
        rows.append((times, np.arange(seq, seq + n), messages))
        seq += n
    ours, theirs = write_both(["a", "b", "c"], rows, chunk_bytes)
    got, want = decoded(ours), decoded(theirs)
    assert got["messages"] == want["messages"] and got["streamed"] == want["streamed"]
    assert len(got["messages"]) == 3 * 288
    for key in ("meta", "counts", "schemas", "channels"):
        assert got[key] == want[key], key
    assert got["chunks"] > 3 if chunk_bytes == 300 else got["chunks"] == 3
    assert_message_indexes_point_at_their_messages(ours)


def test_mcapfile_frames_every_record_as_mcaps_records_do():
    """McapFile frames its records itself (mcap.records is slow to import): byte for byte the
    framing of mcap's record classes, non-ASCII strings and empty maps included."""
    from mcap import records as R
    from mcap.data_stream import RecordBuilder

    def theirs(rec):
        b = RecordBuilder()
        rec.write(b)
        return b.end()
    S, M = mcapfile, struct.pack
    cases = [
        (R.Header(profile="", library="dobsim ü"), S.record(S.HEADER, S.text("") + S.text("dobsim ü"))),
        (R.Schema(id=3, name="plänt", encoding="jsonschema", data=b"{}"),
         S.record(S.SCHEMA, M("<H", 3) + S.text("plänt") + S.text("jsonschema") + M("<I", 2) + b"{}")),
        (R.Channel(id=2, topic="/c", message_encoding="json", schema_id=3, metadata={}),
         S.record(S.CHANNEL, M("<HH", 2, 3) + S.text("/c") + S.text("json") + S.string_map({}))),
        (R.Metadata(name="run", metadata={"k": "v", "ü": "a b"}),
         S.record(S.METADATA, S.text("run") + S.string_map({"k": "v", "ü": "a b"}))),
        (R.MetadataIndex(offset=7, length=9, name="run"), S.record(S.METADATA_INDEX, M("<QQ", 7, 9) + S.text("run"))),
        (R.Chunk(compression="zstd", data=b"xyz", message_start_time=1, message_end_time=2, uncompressed_crc=5,
                 uncompressed_size=6),
         S.record(S.CHUNK, M("<QQQI", 1, 2, 6, 5) + S.text("zstd") + M("<Q", 3) + b"xyz")),
        (R.ChunkIndex(message_start_time=1, message_end_time=2, chunk_start_offset=3, chunk_length=4,
                      message_index_offsets={1: 10, 2: 20}, message_index_length=5, compression="zstd",
                      compressed_size=6, uncompressed_size=7),
         S.record(S.CHUNK_INDEX, M("<QQQQ", 1, 2, 3, 4) + S.id_map({1: 10, 2: 20}) + M("<Q", 5) + S.text("zstd")
                  + M("<QQ", 6, 7))),
        (R.Statistics(message_count=9, schema_count=1, channel_count=2, attachment_count=0, metadata_count=1,
                      chunk_count=3, message_start_time=4, message_end_time=5, channel_message_counts={1: 4, 2: 5}),
         S.record(S.STATISTICS, M("<QHIIIIQQ", 9, 1, 2, 0, 1, 3, 4, 5) + S.id_map({1: 4, 2: 5}))),
        (R.SummaryOffset(group_opcode=S.CHUNK_INDEX, group_start=11, group_length=12),
         S.record(S.SUMMARY_OFFSET, M("<BQQ", S.CHUNK_INDEX, 11, 12))),
        (R.DataEnd(data_section_crc=0), S.record(S.DATA_END, M("<I", 0))),
        (R.Footer(summary_start=1, summary_offset_start=2, summary_crc=3), S.record(S.FOOTER, M("<QQI", 1, 2, 3))),
        (R.MessageIndex(channel_id=4, records=[(1, 2), (3, 4)]),
         S.record(S.MESSAGE_INDEX, M("<HI", 4, 32) + np.array([1, 2, 3, 4], "<u8").tobytes())),
    ]
    for rec, ours in cases:
        assert ours == theirs(rec), type(rec).__name__


def assert_message_indexes_point_at_their_messages(raw):
    """Each MessageIndex entry after a chunk is the offset of a message of its channel and log
    time in that chunk's records (readers that seek use them; reading whole chunks does not)."""
    import zstandard
    chunk, seen = None, 0
    for r in StreamReader(io.BytesIO(raw), skip_magic=False, emit_chunks=True).records:
        if isinstance(r, Chunk):
            chunk = zstandard.ZstdDecompressor().decompress(r.data, max_output_size=r.uncompressed_size)
        elif isinstance(r, MessageIndex):
            for t, off in r.records:
                opcode, _, channel, _, log_time = struct.unpack_from("<BQHIQ", chunk, off)
                assert (opcode, channel, log_time) == (0x05, r.channel_id, t)
                seen += 1
    assert seen > 0
    for index in make_reader(io.BytesIO(raw)).get_summary().chunk_indexes:
        at = index.chunk_start_offset + index.chunk_length
        assert struct.unpack_from("<B", raw, index.chunk_start_offset) == (0x06,)
        for cid, off in index.message_index_offsets.items():
            assert struct.unpack_from("<BQH", raw, off)[::2] == (0x07, cid) and at <= off
        assert off + struct.unpack_from("<Q", raw, off + 1)[0] + 9 == at + index.message_index_length


def test_a_runs_mcap_holds_every_recorded_value(example_built, tmp_path):
    """A real run with Real, Integer and Boolean outputs (the example and the C Counter FMU are
    covered elsewhere): every message decodes to the row the CSV holds."""
    out = tmp_path / "out"
    r = simulate(example_built / "ssp" / "example" / "msd_pd.ssp", out_dir=out, stop=2.0)
    with open(out / "results.mcap", "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        by_topic = {}
        for _, channel, m in reader.iter_messages():
            by_topic.setdefault(channel.topic[1:], []).append((m.log_time, json.loads(m.data)))
    assert set(by_topic) == {n.split(".")[0] for n in r.names}
    for comp, msgs in by_topic.items():
        assert [t for t, _ in msgs] == [round(x * 1e9) for x in r.time]
        for name in (n for n in r.names if n.startswith(comp + ".")):
            assert [d[name[len(comp) + 1:]] for _, d in msgs] == r[name].tolist(), name


def test_without_the_compiled_row_text_a_run_writes_the_same_files(built, tmp_path, monkeypatch):
    if rowtext._rowtext is None:
        pytest.skip("dobsim.orchestrator._rowtext is not built here")
    ssp = built / "ssp" / "oadp" / "oadp.ssp"
    simulate(ssp, out_dir=tmp_path / "fast", stop=0.5)
    monkeypatch.setattr(rowtext, "_rowtext", None)
    simulate(ssp, out_dir=tmp_path / "plain", stop=0.5)
    assert (tmp_path / "fast" / "results.csv").read_bytes() == (tmp_path / "plain" / "results.csv").read_bytes()
    got, want = (decoded((tmp_path / d / "results.mcap").read_bytes()) for d in ("fast", "plain"))
    assert got["messages"] == want["messages"] and len(got["messages"]) == 7 * 501


def test_a_negative_start_time_shifts_mcap_log_times_to_start_at_zero(example_built, tmp_path):
    out = tmp_path / "out"
    r = simulate(example_built / "ssp" / "example" / "msd_pd.ssp", out_dir=out, start=-0.5, stop=0.0)
    with open(out / "results.mcap", "rb") as f:
        msgs = [(m.log_time, json.loads(m.data)["time"]) for _, _, m in make_reader(f).iter_messages(topics=["/plant"])]
    assert msgs[0] == (0, -0.5) and msgs[-1] == (500_000_000, 0.0) and len(msgs) == r.rows


def test_read_csv_leaves_out_a_last_row_cut_by_a_kill(example_built, tmp_path):
    """A SIGKILL inside a write(2) may cut results.csv at a page: the whole rows are read back
    and the cut line is named, not parsed."""
    out = tmp_path / "out"
    r = simulate(example_built / "ssp" / "example" / "msd_pd.ssp", out_dir=out, stop=1.0)
    path = out / "results.csv"
    text = path.read_text()
    path.write_text(text[:len(text) - 7])  # inside the last row
    with pytest.warns(UserWarning, match=r"results\.csv: the last line is cut .*; it is left out"):
        back = read_csv(path)
    assert back.time.tolist() == r.time[:-1].tolist()
    for n in r.names:
        assert back[n].tolist() == r[n][:-1].tolist(), n
