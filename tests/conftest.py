"""Session fixtures: every FMU and SSP archive is built once per test session, for real."""
import warnings
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def built(tmp_path_factory):
    """Folder with fmus/<Model>.fmu and ssp/<folder>/<system>.ssp, built by `dobsim build`."""
    from orchestrator.cli import build
    out = tmp_path_factory.mktemp("build")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        build(out, progress=lambda msg: None)
    return Path(out)


@pytest.fixture(scope="session")
def example_ssp(built):
    return built / "ssp" / "example" / "msd_pd.ssp"
