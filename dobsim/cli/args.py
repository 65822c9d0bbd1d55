"""Argument types shared by the subcommands (``--param``, ``--rate``)."""
from __future__ import annotations

import argparse


def parameter(text):
    """``COMP.VAR=VALUE`` -> (name, the value's text), read as the variable's type when the
    system is loaded (Real, Integer, Boolean true/false/1/0, an Enumeration item's name or
    value, a String as given); a one-FMU run also takes ``VAR=VALUE``."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected component.variable=value, got {text!r}")
    return name.strip(), value


def rate(text):
    """``COMP=N`` -> (name, N)."""
    name, sep, every = text.partition("=")
    if not sep or not every.isdigit():
        raise argparse.ArgumentTypeError(f"expected component=N, got {text!r}")
    return name, int(every)
