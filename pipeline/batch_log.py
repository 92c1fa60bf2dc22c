# SPDX-License-Identifier: GPL-3.0-or-later
"""What a batch run prints: a progress bar on a terminal, a line per asset
otherwise (with the asset's and its objects' warnings under it), or, with
``--quiet``, only failures and the last line."""

import sys

__all__ = ["Reporter", "warnings_of"]


def warnings_of(summary):
    """The asset's warnings, then each object's, prefixed with its name."""
    found = list(summary.get("warnings") or ())
    for entry in summary.get("objects") or ():
        found += [f"object {entry.get('name')!r}: {text}" for text in entry.get("warnings") or ()]
    return found


class Reporter:
    """Prints a run's progress to ``stream`` (stderr)."""

    def __init__(self, total, quiet=False, stream=None):
        self.total, self.quiet = total, quiet
        self.stream = stream or sys.stderr
        self.bar = self.stream.isatty() and not quiet
        self.count = self.failures = self.skipped = 0

    def done(self, summary):
        self.count += 1
        status = summary["status"]
        self.failures += status == "failed"
        self.skipped += status == "skipped"
        name = summary.get("relative") or summary["input"]
        lines = []
        if status == "failed":
            lines.append(f"FAILED {name}: {summary['error']}")
        elif not self.quiet:
            if status == "skipped":
                lines.append(f"skipped {name}: up to date ({summary['output']})")
            else:
                objects = summary.get("objects") or []
                faces = sum(o.get("faces_out") or 0 for o in objects)
                lines.append(f"ok {name} -> {summary['output']} ({len(objects)} object(s), "
                             f"{faces} faces, {summary['seconds']:.2f} s)")
        if not self.quiet:
            lines += [f"  warning: {text}" for text in warnings_of(summary)]
        if self.bar:
            width = 30
            filled = width * self.count // max(self.total, 1)
            self.stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] "
                              f"{self.count}/{self.total} {self.failures} failed  "
                              f"{name[:40]:<40}")
            if status == "failed" or len(lines) > 1:
                self.stream.write("\n" + "\n".join(lines[status != "failed":]) + "\n")
        elif lines:
            self.stream.write("\n".join(lines) + "\n")
        self.stream.flush()

    def finish(self, total, failed, seconds, summary_file, skipped=0):
        if self.bar:
            self.stream.write("\n")
        kept = f" ({skipped} up to date, skipped)" if skipped else ""
        self.stream.write(f"{total - failed}/{total} assets ok{kept}, {failed} failed in "
                          f"{seconds:.1f} s; summary: {summary_file}\n")
        self.stream.flush()
