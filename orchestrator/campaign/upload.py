"""The system's bytes on every worker: a Dask worker plugin (``--ship bytes``).

The scheduler keeps a registered plugin and sets it up on every worker that joins, those that
replace a timed-out or recycled worker included, so the archive cannot be lost with a worker as a
scattered value (of which Dask keeps a single replica) can.
"""
from __future__ import annotations

from distributed import WorkerPlugin

from dobsim.orchestrator.campaign.worker import materialize


class Upload(WorkerPlugin):
    """Writes a campaign's archive and local .ssv files once per machine (see
    :func:`orchestrator.campaign.worker.materialize`).

    Parameters
    ----------
    payload : dict
        ``sha256`` (hex, of the archive), ``ssp`` (its bytes), ``ssv`` ({key: bytes}).
    """

    def __init__(self, payload):
        self.payload = payload
        self.name = f"dobsim-upload-{payload['sha256'][:16]}"

    def setup(self, worker):
        """Write the payload on the worker's machine (Dask calls this as the worker joins).

        Parameters
        ----------
        worker : distributed.Worker
        """
        materialize(self.payload)
