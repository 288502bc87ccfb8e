#!/usr/bin/env bash
# Run the main job on the bundled gear sample (sets up the environment first).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
source "$root/scripts/bootstrap.sh"
cd "$root"
exec .venv/bin/asmplan run samples/gear9/gear9.usda -o out/gear9 "$@"
