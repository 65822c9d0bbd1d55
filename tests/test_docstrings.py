"""Docstrings are true rather than long: every public function has one, and where it has a
numpydoc Parameters section, the parameters it documents are exactly those of the signature
(python-control's docstring test is the model). A one-line docstring is fine where the name and
signature say it all."""
import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ROOMS = ["dobsim", "orchestrator", "studies", "fmus", "controllers", "plants"]


def _public(name):
    return not name.startswith("_")


def documented_parameters(doc):
    """The names a numpydoc Parameters section lists (None when there is no such section).
    ``a, b : float`` documents both; ``*args``/``**kwargs`` are listed without stars."""
    match = re.search(r"^Parameters\n-{10}\n(.*?)(?=^\S[^\n]*\n-{3,}\n|\Z)", doc, re.M | re.S)
    if match is None:
        return None
    names = []
    for line in match.group(1).splitlines():
        if line and not line[0].isspace():
            head = line.split(" : ")[0]
            names += [n.strip().lstrip("*") for n in head.split(",") if n.strip()]
    return names


def problems(fn, where):
    """What is untrue or missing in fn's docstring (empty when there is nothing)."""
    doc = ast.get_docstring(fn)
    if not doc:
        return [f"{where}: no docstring"]
    documented = documented_parameters(doc)
    if documented is None:
        return []
    a = fn.args
    args = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs if x.arg not in ("self", "cls")]
    args += [x.arg for x in (a.vararg, a.kwarg) if x is not None]
    out = []
    if extra := [n for n in documented if n not in args]:
        out.append(f"{where}: documents {', '.join(extra)}, not in the signature")
    if missing := [n for n in args if n not in documented]:
        out.append(f"{where}: does not document {', '.join(missing)}")
    return out


def public_functions(folder):
    for path in sorted((ROOT / folder).rglob("*.py")):
        tree = ast.parse(path.read_text())
        rel = path.relative_to(ROOT)
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _public(node.name):
                yield node, f"{rel}:{node.lineno} {node.name}()"
            elif isinstance(node, ast.ClassDef) and _public(node.name):
                for item in node.body:
                    if (isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)) and _public(item.name)
                            and not any(isinstance(d, ast.Name) and d.id == "property" for d in item.decorator_list)):
                        yield item, f"{rel}:{item.lineno} {node.name}.{item.name}()"


@pytest.mark.parametrize("folder", ["dobsim", "orchestrator", "studies", "fmus/tooling"])
def test_public_functions_have_docstrings(folder):
    found = [p for fn, where in public_functions(folder) for p in problems(fn, where) if "no docstring" in p]
    assert not found, f"{len(found)} docstring problems in {folder}/:\n" + "\n".join(found)


@pytest.mark.parametrize("folder", ROOMS)
def test_documented_parameters_match_the_signature(folder):
    """Everywhere (wrappers and algorithms too): a Parameters section never names a parameter
    the function does not have, nor leaves one out."""
    found = [p for fn, where in public_functions(folder) for p in problems(fn, where) if "no docstring" not in p]
    assert not found, f"{len(found)} docstring problems in {folder}/:\n" + "\n".join(found)


def test_the_check_itself_sees_untrue_parameters():
    tree = ast.parse('''
def good(x, *, scale=2):
    """Scale.

    Parameters
    ----------
    x, scale : float
        Value and factor.

    Returns
    -------
    float
    """
    return scale * x

def short(x):
    """Double x."""
    return 2 * x

def bad(x, y):
    """Add.

    Parameters
    ----------
    x : float
    z : float
    """
    return x + y

def none(x):
    return x
''')
    good, short, bad, none = tree.body
    assert problems(good, "good") == [] and problems(short, "short") == []
    assert problems(bad, "bad") == ["bad: documents z, not in the signature", "bad: does not document y"]
    assert problems(none, "none") == ["none: no docstring"]
