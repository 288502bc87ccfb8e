# FreeCAD runs this at start-up (also under freecadcmd) with this folder on sys.path,
# so `import asmplan_freecad` works from macros and scripts. Nothing else to set up.
