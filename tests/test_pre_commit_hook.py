"""The pre-commit hook (.pre-commit-hooks.yaml), used the way another project uses it.

A throwaway git repository holds a good FMU and a broken one (its modelDescription.xml cut in
half); the pre-commit config points at this checkout's committed HEAD (`repo: <this checkout>`).
The `pre-commit` tool installs dobsim from this repository into an environment of its own (from
PyPI: ~55 s here with warm package caches) and runs `dobsim check` on each file; later runs at the
same commit reuse that environment (~10 s for the three tests).

Environments are ~0.8 GB, one per commit, so they live in a cache of these tests
(~/.cache/dobsim-tests) with one config file for every session: `pre-commit gc` then keeps only
the environment of the commit last tested.
"""
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CACHE = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "dobsim-tests"
CONFIG = CACHE / "pre-commit-config.yaml"
pytestmark = pytest.mark.slow  # pre-commit installs dobsim from PyPI into an environment of its own


def git(*args, cwd):
    return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True)


@pytest.fixture(scope="module")
def project(built, tmp_path_factory):
    """A throwaway git repository with good.fmu and broken.fmu; CONFIG points pre-commit at
    this checkout's HEAD."""
    head = git("rev-parse", "HEAD", cwd=ROOT)
    if head.returncode != 0:
        pytest.skip("not a git checkout of dobsim: pre-commit installs hooks from git")
    rev = head.stdout.strip()
    assert git("cat-file", "-e", f"{rev}:.pre-commit-hooks.yaml", cwd=ROOT).returncode == 0, \
        ".pre-commit-hooks.yaml is not committed"
    d = tmp_path_factory.mktemp("precommit")
    assert git("init", "-q", cwd=d).returncode == 0
    good = d / "good.fmu"
    shutil.copy(built / "fmus" / "MassSpringDamper.fmu", good)
    with zipfile.ZipFile(good) as zin, zipfile.ZipFile(d / "broken.fmu", "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            zout.writestr(item, data[:len(data) // 2] if item.filename == "modelDescription.xml" else data)
    assert git("add", "-A", cwd=d).returncode == 0
    CACHE.mkdir(parents=True, exist_ok=True)
    CONFIG.write_text(f"repos:\n- repo: {ROOT}\n  rev: {rev}\n  hooks:\n  - id: dobsim-check\n")
    yield d
    pre_commit("gc", cwd=d)  # drops the environments of earlier commits


def pre_commit(*args, cwd):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # the hook's own install only
    env["PRE_COMMIT_HOME"] = str(CACHE / "pre-commit")
    config = ["--config", str(CONFIG)] if args[0] == "run" else []
    return subprocess.run([sys.executable, "-m", "pre_commit", *args, *config], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=900)


def test_hook_passes_a_good_fmu(project):
    r = pre_commit("run", "--files", "good.fmu", cwd=project)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "dobsim check" in r.stdout and "Passed" in r.stdout


def test_hook_fails_a_broken_fmu_and_names_it(project):
    r = pre_commit("run", "--files", "broken.fmu", cwd=project)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "Failed" in r.stdout and "exit code: 1" in r.stdout
    (line,) = [x for x in r.stdout.splitlines() if x.startswith("broken.fmu")]
    assert "not well-formed XML" in line and line.endswith("[xml]")
    assert "good.fmu" not in r.stdout


def test_hook_skips_files_it_does_not_gate(project):
    (project / "notes.txt").write_text("not an FMU")
    git("add", "notes.txt", cwd=project)
    r = pre_commit("run", "--files", "notes.txt", cwd=project)
    assert r.returncode == 0 and "(no files to check)Skipped" in r.stdout, r.stdout
