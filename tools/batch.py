"""Subdivide many asset files headless: the command for pipelines and CI.

    .venv/bin/python tools/batch.py ASSET_OR_FOLDER... --out OUT [--scheme loop] [--levels 2]
        [--format obj|ply|stl|glb|gltf|blend] [--option tension=0.05] [--override 'Wheel*:levels=3']
        [--compare] [--jobs N] [--shard I/N] [--quiet] [--overwrite] [--timeout S]
    blender --background --factory-startup --python tools/batch.py -- <the same arguments>

``--help`` lists every option; pipeline/batch_cli.py says how a run goes. Exit
code 0 when every asset succeeded, 1 when any failed, 2 for a bad command line.
The run starts this script again as its workers (``--worker PLAN``), which
process the assets with Blender (operators/batch_io.py).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))   # Blender's --python does not add it
from addon_package import load_addon  # noqa: E402


def main():
    load_addon()
    from subdivision_schemes.pipeline import batch_cli, batch_workers

    arguments = batch_cli.script_arguments(None)
    if arguments[:1] == ["--worker"]:
        from subdivision_schemes.operators import batch_io
        return batch_workers.worker_main(Path(arguments[1]), batch_io.process_file)
    return batch_cli.main()


if __name__ == "__main__":
    sys.exit(main())
