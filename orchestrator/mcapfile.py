"""An MCAP file written a block of rows at a time.

What this module adds to the ``mcap`` package's writer is the block: all messages of a block of
rows become chunks (zstd level 1, at most about 1 MB uncompressed) with their message indexes in
one pass. ``mcap.writer.Writer`` frames each message in Python (about 5 µs a message, measured):
for a 7-component system recording every step that cost as much as the simulation itself. The
file layout is the one ``Writer`` writes (header, schemas and channels, metadata, chunks each
followed by its message indexes, data end, a summary with schemas, channels, statistics, chunk
and metadata indexes and summary offsets, footer). The records are framed here, byte for byte as
``mcap.records`` frames them (tests/test_results_files.py): importing that module (its
dataclasses) took longer than a short run writes its file.
"""
from __future__ import annotations

import struct
import zlib
from collections import defaultdict

import numpy as np
import zstandard

from dobsim.orchestrator.rowtext import Messages, mcap_messages

CHUNK_BYTES = 1 << 20          # uncompressed bytes per chunk, as mcap's Writer
# the file's magic, as mcap.writer.MCAP0_MAGIC: importing mcap.writer (importlib.metadata, email)
# cost a short run more than writing its file
MCAP0_MAGIC = b"\x89MCAP0\r\n"

# record opcodes (MCAP specification, "Records")
HEADER, FOOTER, SCHEMA, CHANNEL, CHUNK, MESSAGE_INDEX, CHUNK_INDEX = 0x01, 0x02, 0x03, 0x04, 0x06, 0x07, 0x08
ATTACHMENT_INDEX, STATISTICS, METADATA, METADATA_INDEX, SUMMARY_OFFSET, DATA_END = 0x0A, 0x0B, 0x0C, 0x0D, 0x0E, 0x0F


def record(opcode, body):
    """A framed record: opcode (uint8), body length (uint64), body."""
    return struct.pack("<BQ", opcode, len(body)) + body


def text(value):
    """A string field: uint32 byte length, UTF-8 bytes."""
    data = value.encode()
    return struct.pack("<I", len(data)) + data


def string_map(pairs):
    """A Map<string, string> field: uint32 byte length, then key and value strings."""
    data = b"".join(text(k) + text(v) for k, v in pairs.items())
    return struct.pack("<I", len(data)) + data


def id_map(pairs):
    """A Map<uint16, uint64> field (channel id to offset or count)."""
    return struct.pack("<I", 10 * len(pairs)) + b"".join(struct.pack("<HQ", k, v) for k, v in pairs.items())


class McapFile:
    """Write an MCAP file to the binary stream ``f`` (kept open; the caller closes it).

    Parameters
    ----------
    f : binary file
        Opened for writing at its start.
    library : str
        The header's library field.
    chunk_bytes : int
        Uncompressed bytes per chunk at most (a row larger than that is a chunk of its own).
    """

    def __init__(self, f, library, chunk_bytes=CHUNK_BYTES):
        self._f, self._pos, self._chunk_bytes = f, 0, chunk_bytes
        # level 1: half the time of the default 3 on a run's JSON rows, and no larger (measured)
        self._zstd = zstandard.ZstdCompressor(level=1)
        self._schemas, self._channels, self._chunks, self._metadata = [], [], [], []
        self._counts = defaultdict(int)
        self._span = None   # (first, last) log time [ns]
        self._write(MCAP0_MAGIC + record(HEADER, text("") + text(library)))

    def _write(self, data):
        """Append whole records or nothing: a failed write (a full disk) is cut back."""
        try:
            view = memoryview(data)
            while view:
                view = view[self._f.write(view):]
            self._f.flush()
        except OSError:
            self._f.truncate(self._pos)
            raise
        self._pos += len(data)

    def schema(self, name, encoding, data):
        """Add a schema record.

        Parameters
        ----------
        name, encoding : str
            The schema's name and encoding ("jsonschema").
        data : bytes
            The schema itself.

        Returns
        -------
        int
            Its id (1, 2, ...).
        """
        sid = len(self._schemas) + 1
        framed = record(SCHEMA, struct.pack("<H", sid) + text(name) + text(encoding)
                        + struct.pack("<I", len(data)) + data)
        self._write(framed)
        self._schemas.append(framed)  # repeated in the summary
        return sid

    def channel(self, topic, encoding, schema_id):
        """Add a channel record.

        Parameters
        ----------
        topic, encoding : str
            The channel's topic ("/component") and message encoding ("json").
        schema_id : int
            Its messages' schema.

        Returns
        -------
        int
            Its id (1, 2, ...).
        """
        cid = len(self._channels) + 1
        framed = record(CHANNEL, struct.pack("<HH", cid, schema_id) + text(topic) + text(encoding) + string_map({}))
        self._write(framed)
        self._channels.append(framed)  # repeated in the summary
        return cid

    def metadata(self, name, data):
        """Add a metadata record (indexed in the summary).

        Parameters
        ----------
        name : str
            The record's name.
        data : dict of str to str
            Its key-value pairs.
        """
        framed = record(METADATA, text(name) + string_map(data))
        index = record(METADATA_INDEX, struct.pack("<QQ", self._pos, len(framed)) + text(name))
        self._write(framed)
        self._metadata.append(index)

    def rows(self, log_times, sequences, messages):
        """Write a block of rows: row i holds one message per channel, in channel order.

        Parameters
        ----------
        log_times : numpy.ndarray of uint64, shape (n,)
            Log (and publish) time of row i [ns], nondecreasing.
        sequences : numpy.ndarray of int, shape (n,)
            Sequence number of row i.
        messages : list of (channel id, Messages or list of n bytes)
            The encoded messages of each channel (:class:`rowtext.Messages`: in one buffer).
        """
        n = len(log_times)
        ids = [cid for cid, _ in messages]
        data = [m if isinstance(m, Messages) else Messages.of(m) for _, m in messages]
        # each record's size: its payload and 31 bytes of header (opcode, length, channel, sequence, times)
        sizes = np.array([m.sizes() for m in data], np.int64).reshape(len(ids), n).T + 31
        row_end = np.cumsum(sizes.sum(axis=1))   # bytes up to the end of row i
        start = 0
        while start < n:
            before = row_end[start - 1] if start else 0
            stop = max(start + 1, int(np.searchsorted(row_end, before + self._chunk_bytes, side="right")))
            self._chunk(ids, log_times[start:stop], sequences[start:stop], [m.rows(start, stop) for m in data],
                        sizes[start:stop])
            start = stop

    def _chunk(self, ids, log_times, sequences, messages, sizes):
        body = mcap_messages(log_times, sequences, ids, messages)
        offsets = np.concatenate([[0], np.cumsum(sizes.ravel())[:-1]]).reshape(sizes.shape)
        first, last = int(log_times[0]), int(log_times[-1])
        packed = self._zstd.compress(body)
        chunk = record(CHUNK, struct.pack("<QQQI", first, last, len(body), zlib.crc32(body)) + text("zstd")
                       + struct.pack("<Q", len(packed)) + packed)
        index_at, indexes = {}, []
        at = self._pos + len(chunk)
        for j, cid in enumerate(ids):  # MessageIndex: channel id, byte length, (log time, offset) pairs
            pairs = np.column_stack([log_times, offsets[:, j]]).astype("<u8").tobytes()
            framed = record(MESSAGE_INDEX, struct.pack("<HI", cid, len(pairs)) + pairs)
            index_at[cid] = at
            at += len(framed)
            indexes.append(framed)
        index = b"".join(indexes)
        self._chunks.append(record(CHUNK_INDEX, struct.pack("<QQQQ", first, last, self._pos, len(chunk))
                                   + id_map(index_at) + struct.pack("<Q", len(index)) + text("zstd")
                                   + struct.pack("<QQ", len(packed), len(body))))
        try:
            self._write(chunk + index)
        except OSError:
            self._chunks.pop()
            raise
        for cid in ids:
            self._counts[cid] += len(log_times)
        self._span = (first if self._span is None else self._span[0], last)

    def finish(self):
        """Write the data end, the summary and the footer (the stream stays open)."""
        data_end = record(DATA_END, struct.pack("<I", 0))
        summary, offsets, start = bytearray(), [], self._pos + len(data_end)
        first, last = self._span or (0, 0)
        statistics = record(STATISTICS, struct.pack(
            "<QHIIIIQQ", sum(self._counts.values()), len(self._schemas), len(self._channels), 0, len(self._metadata),
            len(self._chunks), first, last) + id_map(self._counts))
        groups = [(SCHEMA, self._schemas), (CHANNEL, self._channels), (STATISTICS, [statistics]),
                  (CHUNK_INDEX, self._chunks), (ATTACHMENT_INDEX, []), (METADATA_INDEX, self._metadata)]
        for opcode, records in groups:
            framed = b"".join(records)
            offsets.append(record(SUMMARY_OFFSET, struct.pack("<BQQ", opcode, start + len(summary), len(framed))))
            summary += framed
        offset_start = start + len(summary)
        summary += b"".join(offsets)
        crc = zlib.crc32(struct.pack("<BQQQ", FOOTER, 20, start, offset_start), zlib.crc32(summary))
        self._write(data_end + bytes(summary) + record(FOOTER, struct.pack("<QQI", start, offset_start, crc))
                    + MCAP0_MAGIC)
