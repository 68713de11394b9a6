"""Results come home: a worker that cannot see the client's study or tuning folder simulates into
a temporary folder of its own and returns the run's files; the client writes them into its folder.

Whether a worker sees the folder is tested, not assumed: the client writes a random token into the
folder's runs/ directory and a worker writes in place only if it reads that token back there.
FESSIM_SHARED_DISK=no in a worker's environment makes it bring its results home even when it could
see the folder (e.g. a slow network disk).

The client writes what comes home through ResultsFolder.write_returned: every file to a temporary
name, then renamed, metrics.json last and only once every file matches the size and SHA-256 metrics.json
records, so the store's resume and verification rules (fessim.store.results_folder) hold. Files up to
INLINE_LIMIT_BYTES travel with the task's result (a 30 s run's files are about 3 MB); a larger one
(the states of a long run) stays on the worker and is pulled in CHUNK_BYTES pieces, then deleted.
"""

from __future__ import annotations

import os
import secrets
import shutil
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterable

from fessim.core.atomic import write_text_atomically
from fessim.store.results_folder import ResultsFolder, TransferFailed

TOKEN_NAME = ".fessim-shared-disk-token"
INLINE_LIMIT_BYTES = 32 << 20
CHUNK_BYTES = 16 << 20


def write_token(runs_dir: Path) -> str:
    """Write a fresh random token into runs_dir (atomically) and return it."""
    token = secrets.token_hex(16)
    write_text_atomically(Path(runs_dir) / TOKEN_NAME, token)
    return token


def remove_token(runs_dir: Path) -> None:
    (Path(runs_dir) / TOKEN_NAME).unlink(missing_ok=True)


def sees_folder(runs_dir: str | Path, token: str) -> bool:
    """True when this process reads `token` in runs_dir: it shares the client's disk."""
    if os.environ.get("FESSIM_SHARED_DISK", "").strip().lower() in {"no", "0", "false"}:
        return False
    try:
        return (Path(runs_dir) / TOKEN_NAME).read_text() == token
    except (OSError, UnicodeDecodeError):
        return False


def simulate_away(simulate_into: Callable[[Path], str], run_name: str, inline_limit_bytes: int) -> dict[str, Any]:
    """Worker side: simulate into a temporary folder; return the status, the files up to
    inline_limit_bytes by name, and where the larger ones wait (this worker, its folder, sizes)."""
    from fessim.execution.worker_check import this_worker_address

    scratch = Path(tempfile.mkdtemp(prefix="fessim-run-"))
    try:
        local = scratch / run_name
        status = simulate_into(local)
        files = [path for path in sorted(local.iterdir()) if path.is_file() and not path.name.startswith(".")]
        held = {path.name: path.stat().st_size for path in files
                if path.stat().st_size > inline_limit_bytes and path.name != "metrics.json"}
        outcome = {"status": status, "files": {p.name: p.read_bytes() for p in files if p.name not in held},
                   "held": held, "holder": this_worker_address() if held else None,
                   "held_dir": str(local) if held else None}
    except BaseException:
        shutil.rmtree(scratch, ignore_errors=True)
        raise
    if not held:
        shutil.rmtree(scratch, ignore_errors=True)
    return outcome


def read_chunk(path: str, offset: int, size: int) -> bytes:
    """Worker side: `size` bytes of a held file from `offset`."""
    with open(path, "rb") as stream:
        stream.seek(offset)
        return stream.read(size)


def discard(held_dir: str) -> None:
    """Worker side: delete a run's temporary folder once its files are home."""
    shutil.rmtree(Path(held_dir).parent, ignore_errors=True)


def bring_home(client: Any, folder: Path, outcome: dict[str, Any], chunk_bytes: int = CHUNK_BYTES) -> None:
    """Client side: write a run's returned files into folder, pulling the held ones from their
    worker; TransferFailed when they do not come home whole."""
    holder = outcome.get("holder")

    def on_holder(function, *args):
        try:
            answer = client.run(function, *args, workers=[holder], on_error="return")
        except Exception as error:  # noqa: BLE001 - any failure to reach the holder: the run is lost
            raise TransferFailed(f"lost {holder}: {type(error).__name__}: {error}") from None
        if holder not in answer or isinstance(answer[holder], BaseException):
            raise TransferFailed(f"lost {holder}: {answer.get(holder, 'gone')}")
        return answer[holder]

    def chunks(name: str, size: int) -> Iterable[bytes]:
        for offset in range(0, size, chunk_bytes):
            yield on_holder(read_chunk, f"{outcome['held_dir']}/{name}", offset, min(chunk_bytes, size - offset))

    ResultsFolder(folder).write_returned(outcome["files"],
                                         {name: chunks(name, size) for name, size in outcome.get("held", {}).items()})
    if holder:
        try:
            on_holder(discard, outcome["held_dir"])
        except TransferFailed:
            pass  # the files are home; the worker's temporary folder went with it

