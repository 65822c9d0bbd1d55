"""Simulation results in memory (numpy, by name) and on disk (CSV, MCAP), written as the run goes.

CSV: ``results.csv`` with header ``time,component.variable,...`` and ``results.units.csv`` (the
same header, then one row of units). MCAP: one topic per component (``/component``), a JSON-schema
channel whose messages hold the simulation ``time`` and that component's outputs, log_time in ns,
plus a ``dobsim`` metadata record (system, master, step, every parameter and every seed).
"""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np


class Result:
    """time (K,) and data (K, n) with column names 'component.variable'."""

    def __init__(self, names, units, meta, capacity):
        self.names, self.units, self.meta = list(names), list(units), dict(meta)
        self._index = {n: i for i, n in enumerate(self.names)}
        self._time = np.empty(capacity)
        self._data = np.empty((capacity, len(self.names)))
        self.rows = 0

    def append(self, t, row):
        self._time[self.rows] = t
        self._data[self.rows] = row
        self.rows += 1

    @property
    def time(self):
        return self._time[:self.rows]

    @property
    def data(self):
        return self._data[:self.rows]

    def __getitem__(self, name):
        try:
            return self._data[:self.rows, self._index[name]]
        except KeyError:
            raise KeyError(f"no signal {name!r}; recorded: {', '.join(self.names)}") from None

    def __contains__(self, name):
        return name in self._index

    def vector(self, name):
        """Columns name[1], name[2], ... stacked as (K, n)."""
        cols = [i for n, i in self._index.items() if n.startswith(name + "[")]
        if not cols:
            return self[name][:, None]
        return self._data[:self.rows, cols]

    def window(self, name, t0, t1=np.inf):
        """Values of a signal for t0 <= t <= t1."""
        mask = (self.time >= t0 - 1e-12) & (self.time <= t1 + 1e-12)
        return self[name][mask]


def signal_names(instances, recorded):
    """Column names and units for the recorded outputs of each component."""
    names, units = [], []
    for comp, variables in recorded:
        for v in variables:
            names.append(f"{comp}.{v.name}")
            units.append(v.unit or (v.declaredType.unit if v.declaredType is not None else "") or "")
    return names, units


class CsvWriter:
    def __init__(self, out_dir, names, units):
        out_dir = Path(out_dir)
        self.path = out_dir / "results.csv"
        with open(out_dir / "results.units.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["time"] + names)
            w.writerow(["s"] + units)
        self._f = open(self.path, "w", newline="")
        self._f.write(",".join(["time"] + names) + "\n")

    def write(self, times, rows):
        block = np.column_stack([times, rows])
        np.savetxt(self._f, block, delimiter=",", fmt="%.17g")
        self._f.flush()

    def close(self):
        self._f.close()


class McapWriter:
    def __init__(self, out_dir, components, meta):
        from mcap.writer import Writer
        self.path = Path(out_dir) / "results.mcap"
        self._f = open(self.path, "wb")
        self._w = Writer(self._f)
        self._w.start(profile="", library="dobsim")
        self._channels = []
        for comp, fields in components:  # fields: [(column index, variable name)]
            schema = {"type": "object", "title": comp,
                      "properties": {"time": {"type": "number", "description": "simulation time [s]"},
                                     **{name: {"type": "number"} for _, name in fields}}}
            sid = self._w.register_schema(name=comp, encoding="jsonschema",
                                          data=json.dumps(schema).encode())
            cid = self._w.register_channel(topic=f"/{comp}", message_encoding="json", schema_id=sid)
            self._channels.append((cid, [i for i, _ in fields], [n for _, n in fields]))
        self._w.add_metadata("dobsim", {k: json.dumps(v) if not isinstance(v, str) else v
                                        for k, v in meta.items()})
        self._seq = 0

    def write(self, times, rows):
        for t, row in zip(times, rows):
            ns = int(round(t * 1e9))
            for cid, cols, names in self._channels:
                msg = {"time": float(t)}
                msg.update(zip(names, row[cols].tolist()))
                self._w.add_message(channel_id=cid, log_time=ns, publish_time=ns,
                                    data=json.dumps(msg).encode(), sequence=self._seq)
            self._seq += 1

    def close(self):
        self._w.finish()
        self._f.close()


def read_csv(path):
    """Read a results.csv back as a Result."""
    path = Path(path)
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    units_path = path.with_name(path.stem + ".units.csv")
    units = [""] * (len(header) - 1)
    if units_path.exists():
        with open(units_path) as f:
            rows = list(csv.reader(f))
            units = rows[1][1:] if len(rows) > 1 else units
    res = Result(header[1:], units, {}, len(data))
    for row in data:
        res.append(row[0], row[1:])
    return res
