"""The results file: one JSON line per (throw, method), appended and fsync'ed; reading it back
checks every line and drops only a truncated last one."""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from quadcatch import jsonio
from quadcatch.errors import DataError, StorageError
from quadcatch.experiments.campaign.config import CampaignConfig, throw_seeds
from quadcatch.fileio import STORAGE_ERRNOS

log = logging.getLogger(__name__)


# --- results file -----------------------------------------------------------------------------
def dump_line(record: Mapping[str, Any]) -> str:
    """One record as a JSON line (no NaN; numpy values as numbers/lists)."""
    plain = json.loads(json.dumps(record, default=jsonio.default))  # dataclasses → dicts
    return json.dumps(
        jsonio.plain(plain, nonfinite_to_none=True), allow_nan=False, separators=(",", ":")
    )


_RECORD_KEYS = ("campaign_id", "index", "method", "seed", "result")


def read_results(
    path: Path, config: CampaignConfig, *, repair: bool = False
) -> dict[tuple[int, str], dict[str, Any]]:
    """Read a campaign's ``results.jsonl``.

    A last line without its newline is what a kill during a write (or a full disk) leaves: it is
    dropped (and cut off the file when ``repair``). A line that does not parse as a record, or
    repeats a (throw, method), is corrupt: without ``repair`` it raises :class:`DataError`; with
    ``repair`` it is **quarantined** — appended to ``results.quarantine.jsonl`` beside the file
    with its line number, the results file rewritten without it (atomically) — the good records
    are kept and its throw runs again. A record of another campaign, or of a throw or seed this
    campaign does not have, is not corruption but a wrong folder: it always raises.

    Returns:
        records keyed by (throw index, method).
    """
    path = Path(path)
    if not path.exists():
        return {}
    data = path.read_bytes()
    cut = len(data)
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        if repair:
            with path.open("r+b") as fh:
                fh.truncate(cut)
                fh.flush()
                os.fsync(fh.fileno())
    seeds = throw_seeds(config.seed, config.throws)
    methods = set(config.methods)
    records: dict[tuple[int, str], dict[str, Any]] = {}
    hint = "move it away or choose another --out"
    good: list[bytes] = []
    bad: list[tuple[int, bytes, str]] = []

    def corrupt(lineno: int, raw: bytes, why: str) -> None:
        if not repair:
            raise DataError(
                f"{why}; rerun the campaign to quarantine it (or {hint})",
                path=str(path),
                line=lineno,
            )
        bad.append((lineno, raw, why))

    for lineno, raw in enumerate(data[:cut].splitlines(), start=1):
        try:
            rec = json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError):
            corrupt(lineno, raw, "corrupt results line (not JSON)")
            continue
        if not isinstance(rec, dict) or any(k not in rec for k in _RECORD_KEYS):
            corrupt(lineno, raw, f"not a campaign record (needs {', '.join(_RECORD_KEYS)})")
            continue
        if rec["campaign_id"] != config.campaign_id:
            raise DataError(
                f"record of another campaign ({rec['campaign_id']}, this one is "
                f"{config.campaign_id}); {hint}",
                path=str(path),
                line=lineno,
            )
        idx, method = rec["index"], rec["method"]
        if not isinstance(idx, int) or not 0 <= idx < config.throws or method not in methods:
            raise DataError(
                f"record for throw {idx!r} method {method!r} is outside this campaign; {hint}",
                path=str(path),
                line=lineno,
            )
        if rec["seed"] != seeds[idx]:
            raise DataError(
                f"throw {idx} has seed {rec['seed']}, expected {seeds[idx]}; {hint}",
                path=str(path),
                line=lineno,
            )
        if (idx, method) in records:
            corrupt(lineno, raw, f"throw {idx} method {method} appears twice")
            continue
        records[(idx, method)] = rec
        good.append(raw)
    if bad:
        _quarantine(path, good, bad)
    return records


QUARANTINE_SUFFIX = ".quarantine.jsonl"


def _quarantine(path: Path, good: list[bytes], bad: list[tuple[int, bytes, str]]) -> None:
    """Move the corrupt lines aside (named, with their line numbers and why) and rewrite the
    results file with the good ones, atomically; say so on stderr."""
    qpath = path.with_name(path.stem + QUARANTINE_SUFFIX)
    with qpath.open("a", encoding="utf-8") as fh:
        for lineno, raw, why in bad:
            entry = {"line": lineno, "why": why, "raw": raw.decode("utf-8", errors="replace")}
            fh.write(json.dumps(entry) + "\n")
        fh.flush()
        os.fsync(fh.fileno())
    tmp = path.with_name(f".{path.name}.rewrite")
    with tmp.open("wb") as fh:
        fh.write(b"".join(line + b"\n" for line in good))
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    lines = ", ".join(str(b[0]) for b in bad)
    log.warning(
        "quadcatch: %s: %d corrupt line(s) (%s) moved to %s; %d good record(s) kept, "
        "the rest run again",
        path,
        len(bad),
        lines,
        qpath,
        len(good),
    )


class _ResultsWriter:
    """Appends records, each as one ``write`` of a whole line followed by ``fsync``."""

    def __init__(self, path: Path):
        self.path = path
        self._fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def append(self, record: Mapping[str, Any]) -> str:
        """Append one record; a full or failing disk raises :class:`StorageError` (a partial
        line is what a resume drops)."""
        line = dump_line(record)
        payload = (line + "\n").encode()
        written = 0
        try:
            while written < len(payload):
                written += os.write(self._fd, payload[written:])
            os.fsync(self._fd)
        except OSError as exc:
            if exc.errno not in STORAGE_ERRNOS:
                raise
            raise StorageError(
                f"{self.path}: {exc.strerror} while writing a result; the records before it are "
                "safe — free space, then run the same command again to resume"
            ) from exc
        return line

    def close(self) -> None:
        os.close(self._fd)
