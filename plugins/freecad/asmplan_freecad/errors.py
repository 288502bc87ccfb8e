"""The one exception the plug-in raises: its message is what the user sees, in one line."""

from __future__ import annotations


class PluginError(Exception):
    """Export, run or bring-back failed; the document was not changed."""
