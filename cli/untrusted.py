"""``--no-external-references`` and ``--max-memory``: options for running untrusted input
(batch services). See :mod:`asmplan.geometry.refs` and :mod:`asmplan.limits`."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import click

from .common import FiniteNumber

REFS_HELP = ("Untrusted input: refuse a file whose USD sublayers/references/payloads, glTF buffer or "
             "image URIs or OBJ mtllib point outside its folder or to a URL.")
MEMORY_HELP = "Untrusted input: end with an error past this much memory (GB; data segment, RLIMIT_DATA)."


def options(f: Callable) -> Callable:
    """Add the two options (parameters ``no_external_references``, ``max_memory``)."""
    f = click.option("--max-memory", type=FiniteNumber("GB", "GB"), default=None, help=MEMORY_HELP)(f)
    return click.option("--no-external-references", is_flag=True, help=REFS_HELP)(f)


def guarded(source_param: str = "file") -> Callable[[Callable], Callable]:
    """The two options, applied in this process around the whole command: the input named by
    the command's ``source_param`` is checked first, and the command runs under the cap."""

    def deco(f: Callable) -> Callable:
        @functools.wraps(f)
        def wrapper(*args: Any, no_external_references: bool = False, max_memory: float | None = None,
                    **kw: Any) -> Any:
            from ..limits import memory_cap

            source = kw.get(source_param)
            if no_external_references and source is not None:
                from ..geometry.refs import check_external_references

                check_external_references(source)
            with memory_cap(source, max_memory):
                return f(*args, **kw)

        return options(wrapper)

    return deco
