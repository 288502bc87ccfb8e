"""tooling: the knowledge base that picks tools, grippers and fastening times (seed 000 s. 2.1).

    from asmplan.tooling import select_tools
    selection = select_tools(model)          # default catalogue and rules
    model = selection.apply(model)           # model.tools: part -> [ToolChoice]

The shop-floor catalogue and the rules are TOML files (``data/catalogue.toml``,
``data/rules.toml``) users copy and edit; see docs/tooling.md.
"""

from .attributes import PartFacts, ShapeTolerances, classify_shape, derive
from .catalogue import Catalogue, Gripper, Tool, default_catalogue_path, load_catalogue
from .partsfile import load_parts_file
from .rules import Rules, default_rules_path, load_rules
from .selection import PartSelection, Selection, model_from_assembly, select_tools

__all__ = [
    "Catalogue", "Gripper", "PartFacts", "PartSelection", "Rules", "Selection", "ShapeTolerances", "Tool",
    "classify_shape", "default_catalogue_path", "default_rules_path", "derive", "load_catalogue",
    "load_parts_file", "load_rules", "model_from_assembly", "select_tools",
]
