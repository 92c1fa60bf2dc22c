# SPDX-License-Identifier: GPL-3.0-or-later
"""The batch run's files, written safely: atomic JSON writes, placing a
finished output without replacing what is there unless asked, and the OBJ
exporter's mtllib line."""

import json
import os
import secrets
from pathlib import Path

from .batch_job import BatchError

__all__ = ["write_json", "read_json", "place", "same_file", "rewrite_obj_mtllib"]


def write_json(path, data):
    """Write atomically: a temporary file in the same folder, then rename. The
    file gets the mode any new file gets (0666 less the umask), as the
    exporters' outputs do: readable by whoever may read the outputs."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temp = path.parent / f".tmp-{secrets.token_hex(8)}.json"
    handle = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(handle, "w") as stream:
            json.dump(data, stream, indent=2, sort_keys=True)
        os.replace(temp, path)
    except BaseException:
        temp.unlink(missing_ok=True)
        raise


def read_json(path):
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


def place(path, target, overwrite):
    """Move the finished file ``path`` to ``target``: replacing it when
    ``overwrite``, else atomically refusing an existing one (``os.link``)
    with a ``BatchError``."""
    if overwrite:
        os.replace(path, target)
        return
    try:
        os.link(path, target)       # atomic and refuses an existing target
    except FileExistsError:
        raise BatchError(f"{target}: exists (overwrite is off)") from None
    except OSError:
        if target.exists():
            raise BatchError(f"{target}: exists (overwrite is off)") from None
        os.replace(path, target)   # the filesystem has no hard links
        return
    path.unlink()


def same_file(a, b):
    """True when paths ``a`` and ``b`` name the same file (b need not exist)."""
    try:
        if b.exists():
            return os.path.samefile(a, b)
        return a.resolve() == b.resolve()
    except OSError:
        return False


def rewrite_obj_mtllib(tmp, dst, fixed):
    """The OBJ exporter names its .mtl after the file it writes (``tmp``) and
    points ``mtllib`` at it. Copy ``tmp`` to ``fixed`` with that one line
    rewritten for dst's name (streamed). Returns (the file to place, [(the
    .mtl, where it goes)]); ``tmp`` itself and no .mtl when it wrote none."""
    mtl_tmp = tmp.with_suffix(".mtl")
    if not mtl_tmp.is_file():
        return tmp, []
    wanted = f"mtllib {dst.stem}.mtl\n".encode()
    old = f"mtllib {mtl_tmp.name}".encode()
    with open(tmp, "rb") as source, open(fixed, "wb") as out:
        for _ in range(64):      # the header: a few comment lines, then mtllib
            line = source.readline()
            if not line:
                break
            if line.rstrip(b"\r\n") == old:
                out.write(wanted)
                break
            out.write(line)
        else:
            raise BatchError(f"{dst}: the OBJ exporter wrote no mtllib line for its .mtl")
        while True:
            block = source.read(1 << 20)
            if not block:
                break
            out.write(block)
    return fixed, [(mtl_tmp, dst.with_suffix(".mtl"))]
