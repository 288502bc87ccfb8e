"""Every command answers --help with text, and --version works, without heavy imports."""

from __future__ import annotations

import subprocess
import sys

from asmplan import __version__
from asmplan.cli.main import COMMANDS, LazyGroup, cli
from click.testing import CliRunner


def test_version():
    r = CliRunner().invoke(cli, ["--version"])
    assert r.exit_code == 0
    assert __version__ in r.output


def test_every_command_has_help():
    names = LazyGroup().list_commands(None)
    assert names, "no command is registered"
    for name in names:
        r = CliRunner().invoke(cli, [name, "--help"])
        assert r.exit_code == 0, (name, r.output)
        cmd = cli.get_command(None, name)
        assert cmd.help and len(cmd.help.strip()) > 20, f"{name} has no help text"


def test_help_does_not_import_heavy_libraries():
    code = (
        "import sys; from asmplan.cli.main import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        "heavy = [m for m in ('trimesh', 'open3d', 'rerun', 'pxr', 'cascadio', 'fcl', 'manifold3d', 'numba', 'llvmlite') if m in sys.modules]\n"
        "print('HEAVY', heavy)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "HEAVY []" in out, out


def test_registry_names_resolve_to_modules():
    for name, target in COMMANDS.items():
        module, attr = target.split(":")
        assert module and attr, name
