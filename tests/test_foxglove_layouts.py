"""The Foxglove layouts shipped beside the SSP sources plot signals the systems really record."""
import json
import re
from pathlib import Path

import pytest

from dobsim.orchestrator import simulate

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")

LAYOUTS = sorted((Path(__file__).resolve().parent.parent / "ssp").glob("*/*.foxglove.json"))
PATH = re.compile(r'^/(?P<comp>[A-Za-z_]\w*)\."(?P<var>[^"]+)"$')


def test_every_paper_ships_one_layout():
    assert sorted(p.parent.name for p in LAYOUTS) == ["flexjoint", "liu2024", "oadp", "qcm"]


@pytest.mark.parametrize("layout", LAYOUTS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_layout_plots_recorded_signals(layout, built):
    doc = json.loads(layout.read_text())
    system = built / "ssp" / layout.parent.name / (layout.name.split(".")[0] + ".ssp")
    res = simulate(system, stop=0.002, step=1e-3)
    panels = list(doc["configById"].values())
    assert panels and all(p["paths"] for p in panels)
    for panel in panels:
        for item in panel["paths"]:
            m = PATH.match(item["value"])
            assert m, f"{layout.name}: {item['value']!r} is not /component.\"variable\""
            assert f"{m['comp']}.{m['var']}" in res.names, f"{layout.name}: {item['value']} is not recorded"
    # every panel of the mosaic is placed, and only those
    placed = re.findall(r'"(Plot![^"]+)"', json.dumps(doc["layout"]))
    assert sorted(placed) == sorted(doc["configById"])


def test_paper_layouts_are_written_by_the_one_layout_generator():
    """ssp/layouts.py holds each paper layout's panels; orchestrator/layout.py writes the JSON."""
    from dobsim.ssp import layouts
    assert sorted(layouts.PANELS) == sorted(f"{p.parent.name}/{p.name.split('.')[0]}" for p in LAYOUTS)
    for path in LAYOUTS:
        assert path.read_text(encoding="utf-8") == layouts.text(f"{path.parent.name}/{path.name.split('.')[0]}")
