"""asmplan: assembly sequence planning from CAD assemblies.

Pipeline (see DESIGN): geometry -> extraction -> tooling -> planner -> dfa -> viz.
Stages exchange the documented files of :mod:`asmplan.model` (model JSON) and
:mod:`asmplan.plan` (plan JSON). Heavy libraries are imported where they are used.
"""

__version__ = "0.1.0"
