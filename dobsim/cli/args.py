"""Argument types shared by the subcommands (``--param``, ``--rate``)."""
from __future__ import annotations

import argparse


def parameter(text):
    """``COMP.VAR=VALUE`` -> (name, int or float)."""
    name, sep, value = text.partition("=")
    if not sep or "." not in name:
        raise argparse.ArgumentTypeError(f"expected component.variable=value, got {text!r}")
    try:
        return name, int(value) if value.strip().lstrip("+-").isdigit() else float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: value {value!r} is not a number") from None


def rate(text):
    """``COMP=N`` -> (name, N)."""
    name, sep, every = text.partition("=")
    if not sep or not every.isdigit():
        raise argparse.ArgumentTypeError(f"expected component=N, got {text!r}")
    return name, int(every)
