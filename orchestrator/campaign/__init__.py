"""Campaigns: parameter sweeps and Monte-Carlo runs of one SSP system on Dask, resumable.

    from dobsim.orchestrator import campaign
    cases = campaign.product(campaign.grid({"controller.kp": [8, 16, 32]}), campaign.seeds(range(1, 11)))
    table = campaign.run("build/ssp/example/msd_pd.ssp", cases, {"stop": 5.0}, out="runs/kp",
                         metrics=["e=maxabs(plant.x, t>=4)"])
    table.frame            # pandas DataFrame, one row per case
    campaign.load_cases("runs/kp")

Modules: design (builders, command-line forms), metrics (KPI vocabulary), store (parquet layout),
worker (one case inside a Dask worker), engine (validation, cluster, scheduling); the command
line is :mod:`dobsim.cli.sweep`. Needs the ``sweep`` extra (``pip install 'dobsim[sweep]'``).
"""
from dobsim.extras import require

require("sweep", "dobsim.orchestrator.campaign (dobsim.sweep)")

from dobsim.orchestrator.campaign.design import (DesignError, grid, lhs, product, seeds, sobol, span,  # noqa: E402
                                                 ssv_sets, zipped)
from dobsim.orchestrator.campaign.engine import CampaignError, CaseTable, run  # noqa: E402
from dobsim.orchestrator.campaign.metrics import MetricError  # noqa: E402
from dobsim.orchestrator.campaign.store import load_cases, load_trajectory  # noqa: E402

__all__ = ["run", "CaseTable", "CampaignError", "DesignError", "MetricError", "grid", "span",
           "lhs", "sobol", "seeds", "ssv_sets", "product", "zipped", "load_cases", "load_trajectory"]
