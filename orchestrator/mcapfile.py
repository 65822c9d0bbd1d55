"""An MCAP file written a block of rows at a time.

The records are framed by the ``mcap`` package's record classes; what this module adds is the
block: all messages of a block of rows become chunks (zstd level 1, at most about 1 MB uncompressed)
with their message indexes in one pass. ``mcap.writer.Writer`` frames each message in Python
(about 5 µs a message, measured): for a 7-component system recording every step that cost as
much as the simulation itself. The file layout is the one ``Writer`` writes (header, schemas
and channels, metadata, chunks each followed by its message indexes, data end, a summary with
schemas, channels, statistics, chunk and metadata indexes and summary offsets, footer).
"""
from __future__ import annotations

import struct
import zlib
from collections import defaultdict

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Metadata, MetadataIndex, Schema,
                          Statistics, SummaryOffset)

from dobsim.orchestrator.rowtext import mcap_messages

CHUNK_BYTES = 1 << 20          # uncompressed bytes per chunk, as mcap's Writer
# the file's magic, as mcap.writer.MCAP0_MAGIC: importing mcap.writer (importlib.metadata, email)
# cost a short run more than writing its file
MCAP0_MAGIC = b"\x89MCAP0\r\n"


def _framed(record):
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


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
        self._write(MCAP0_MAGIC + _framed(Header(profile="", library=library)))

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
        record = Schema(id=len(self._schemas) + 1, data=data, encoding=encoding, name=name)
        self._write(_framed(record))
        self._schemas.append(record)
        return record.id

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
        record = Channel(id=len(self._channels) + 1, topic=topic, message_encoding=encoding, schema_id=schema_id,
                         metadata={})
        self._write(_framed(record))
        self._channels.append(record)
        return record.id

    def metadata(self, name, data):
        """Add a metadata record (indexed in the summary).

        Parameters
        ----------
        name : str
            The record's name.
        data : dict of str to str
            Its key-value pairs.
        """
        framed = _framed(Metadata(name=name, metadata=data))
        index = MetadataIndex(offset=self._pos, length=len(framed), name=name)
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
        messages : list of (channel id, list of n bytes)
            The encoded messages of each channel.
        """
        n = len(log_times)
        ids = [cid for cid, _ in messages]
        # each record's size: its payload and 31 bytes of header (opcode, length, channel, sequence, times)
        sizes = np.array([np.fromiter(map(len, data), np.int64, n) for _, data in messages]).reshape(len(ids), n).T + 31
        row_end = np.cumsum(sizes.sum(axis=1))   # bytes up to the end of row i
        start = 0
        while start < n:
            before = row_end[start - 1] if start else 0
            stop = max(start + 1, int(np.searchsorted(row_end, before + self._chunk_bytes, side="right")))
            self._chunk(ids, log_times[start:stop], sequences[start:stop],
                        [data[start:stop] for _, data in messages], sizes[start:stop])
            start = stop

    def _chunk(self, ids, log_times, sequences, messages, sizes):
        body = mcap_messages(log_times, sequences, ids, messages)
        offsets = np.concatenate([[0], np.cumsum(sizes.ravel())[:-1]]).reshape(sizes.shape)
        first, last = int(log_times[0]), int(log_times[-1])
        packed = self._zstd.compress(body)
        chunk = _framed(Chunk(compression="zstd", data=packed, message_start_time=first, message_end_time=last,
                              uncompressed_crc=zlib.crc32(body), uncompressed_size=len(body)))
        index_at, indexes = {}, []
        at = self._pos + len(chunk)
        for j, cid in enumerate(ids):  # MessageIndex: channel id, byte length, (log time, offset) pairs
            pairs = np.column_stack([log_times, offsets[:, j]]).astype("<u8").tobytes()
            record = struct.pack("<BQHI", Opcode.MESSAGE_INDEX, 6 + len(pairs), cid, len(pairs)) + pairs
            index_at[cid] = at
            at += len(record)
            indexes.append(record)
        index = b"".join(indexes)
        self._chunks.append(ChunkIndex(message_start_time=first, message_end_time=last, chunk_start_offset=self._pos,
                                       chunk_length=len(chunk), message_index_offsets=index_at,
                                       message_index_length=len(index), compression="zstd",
                                       compressed_size=len(packed), uncompressed_size=len(body)))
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
        summary, offsets, start = bytearray(), [], self._pos + len(_framed(DataEnd(data_section_crc=0)))
        groups = [(Opcode.SCHEMA, self._schemas), (Opcode.CHANNEL, self._channels),
                  (Opcode.STATISTICS, [Statistics(
                      attachment_count=0, channel_count=len(self._channels), channel_message_counts=dict(self._counts),
                      chunk_count=len(self._chunks), message_count=sum(self._counts.values()),
                      message_end_time=self._span[1] if self._span else 0,
                      message_start_time=self._span[0] if self._span else 0,
                      metadata_count=len(self._metadata), schema_count=len(self._schemas))]),
                  (Opcode.CHUNK_INDEX, self._chunks), (Opcode.ATTACHMENT_INDEX, []),
                  (Opcode.METADATA_INDEX, self._metadata)]
        for opcode, records in groups:
            framed = b"".join(_framed(r) for r in records)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=start + len(summary),
                                         group_length=len(framed)))
            summary += framed
        offset_start = start + len(summary)
        summary += b"".join(_framed(o) for o in offsets)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, start, offset_start), zlib.crc32(summary))
        self._write(_framed(DataEnd(data_section_crc=0)) + bytes(summary)
                    + _framed(Footer(summary_start=start, summary_offset_start=offset_start, summary_crc=crc))
                    + MCAP0_MAGIC)
