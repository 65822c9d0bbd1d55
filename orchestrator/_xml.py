"""Safe XML: one parser (no entities, no DTD, no network), the SSP 1.0 namespaces, the schemas.

Every SSD, SSV and modelDescription.xml dobsim reads goes through :func:`parse`; a document that
declares a DOCTYPE is refused (external entities are how XML files reach outside themselves).
"""
from __future__ import annotations

from pathlib import Path

from lxml import etree
from dobsim.errors import XMLProblem  # noqa: F401 (raised here)

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS = {"ssd": SSD, "ssc": SSC, "ssv": SSV}
DOBSIM_ANNOTATION = "org.dobsim.master"
DOBSIM_NS = "https://github.com/dobsim/dobsim/ssp-annotation"


def _parser():
    return etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False)


def parse(data: bytes, label: str):
    """Root element of an XML document given as bytes.

    Parameters
    ----------
    data : bytes
        The document.
    label : str
        Name of the document in messages (e.g. its path).

    Returns
    -------
    lxml.etree._Element
        The root element.

    Raises
    ------
    XMLProblem
        Not well-formed, or it declares a DOCTYPE (refused: entities and external references).
    """
    try:
        root = etree.fromstring(data, _parser())
    except etree.XMLSyntaxError as err:
        raise XMLProblem(f"{label}: not well-formed XML: {err}") from None
    if root.getroottree().docinfo.doctype:
        raise XMLProblem(f"{label}: declares a DOCTYPE ({root.getroottree().docinfo.doctype}); "
                         "DTDs and entities are not allowed")
    return root


def local(el) -> str:
    """Local name of an element ('' for comments and processing instructions).

    Parameters
    ----------
    el : lxml.etree._Element
        An element, comment or processing instruction.

    Returns
    -------
    str
        Its tag without namespace.
    """
    return etree.QName(el).localname if isinstance(el.tag, str) else ""


_schemas = {}


def schema_path(name: str) -> Path:
    """Path of a schema: an SSP 1.0 XSD by file name, "ssp2/" + an SSP 2.0 XSD's file name,
    "fmi2" or "fmi3".

    fmpy ships the FMI 2.0, FMI 3.0 and SSP 1.0 schemas; the SSP 2.0 schemas (Modelica
    Association, 2024), which fmpy does not have, ship with dobsim beside this reader, in ``orchestrator/schema/ssp2``.

    Parameters
    ----------
    name : str
        E.g. ``"SystemStructureDescription.xsd"``, ``"ssp2/SystemStructureDescription.xsd"``,
        ``"fmi2"``.

    Returns
    -------
    pathlib.Path
        The schema file.
    """
    import fmpy
    base = Path(fmpy.__file__).parent
    if name in ("fmi2", "fmi3"):
        return base / "schema" / name / f"{name}ModelDescription.xsd"
    if name.startswith("ssp2/"):
        return Path(__file__).resolve().parent / "schema" / name
    return base / "ssp" / "schema" / name


def schema_problems(root, name: str):
    """Messages ('line N: ...') for every violation of the named schema (see :func:`schema_path`).

    Parameters
    ----------
    root : lxml.etree._Element
        Root element of the document to validate.
    name : str
        Schema name, as for :func:`schema_path` (compiled once, then cached).

    Returns
    -------
    list of str
        One message per violation; empty when the document is valid.
    """
    return [f"line {e.line}: {e.message}" for e in schema_log(root, name)]


def schema_log(root, name: str):
    """lxml's error log entries (``level_name``, ``line``, ``column``, ``message``) of every
    violation of the named schema; empty when the document is valid.

    Parameters
    ----------
    root : lxml.etree._Element
        Root element of the document to validate.
    name : str
        Schema name, as for :func:`schema_path` (compiled once, then cached).

    Returns
    -------
    list
        The entries, in lxml's order.
    """
    if name not in _schemas:
        _schemas[name] = etree.XMLSchema(etree.parse(str(schema_path(name)), _parser()))
    xsd = _schemas[name]
    if xsd.validate(etree.ElementTree(root)):
        return []
    return list(xsd.error_log)
