"""Subdivide many asset files headless: the command for pipelines and CI.

    .venv/bin/python tools/batch.py ASSET_OR_FOLDER... --out OUT [--scheme loop] [--levels 2]
        [--format obj|ply|stl|glb|gltf|blend] [--option tension=0.05] [--override 'Wheel*:levels=3']
        [--compare] [--jobs N] [--shard I/N] [--quiet] [--overwrite] [--timeout S]
    blender --background --factory-startup --python tools/batch.py -- <the same arguments>

``--help`` lists every option; operators/batch.py says how a run goes. Exit
code 0 when every asset succeeded, 1 when any failed, 2 for a bad command line.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))   # Blender's --python does not add it
from addon_package import load_addon  # noqa: E402


if __name__ == "__main__":
    load_addon()
    from subdivision_schemes.operators import batch

    sys.exit(batch.main())
