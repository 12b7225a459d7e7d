"""Run recordings for replay in the rerun viewer: the only package that imports rerun.

Formers hand a finished ``GridTrace`` or ``SimTrace`` and its ``RunInfo`` to ``record_run``;
``NullRecorder`` stands in for ``--no-record``. Importing this package does not import rerun.
"""

from __future__ import annotations

from shapec.record.recorder import NullRecorder, Recorder, RerunRecorder, record_run, recorder

__all__ = ["NullRecorder", "Recorder", "RerunRecorder", "record_run", "recorder"]
