"""Where a sweep's files live: a local folder (as before) or an fsspec URL (`s3://bucket/prefix`,
`gs://...`, `file://...`).

A trial writes its files in a local folder and, for a URL, uploads each one whole after every
write: object stores replace an object in one PUT, so a killed writer leaves the previous file;
other remote filesystems get a temporary name and a rename. A retried trial downloads its
stored files first, on whichever node it runs. Credentials come from the client library's own
environment and configuration (AWS_* variables, ~/.aws, gcloud), never from the URL, so they
never reach the store or any output.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import tempfile
import uuid
from pathlib import Path
from typing import Any, BinaryIO

import optuna

from sweeper.errors import SweeperError

ARTIFACT_STORE = "optuna-artifacts"  # folder under the artifacts root that the dashboard serves
SCHEME = re.compile(r"^([A-Za-z][A-Za-z0-9+.\-]*)://")
OBJECT_STORES = {"s3", "s3a", "gs", "gcs", "az", "abfs", "abfss", "memory"}  # one PUT is atomic
EXAMPLES = "a local folder or an fsspec URL such as s3://bucket/prefix, gs://bucket/prefix"


def local_path(location: str) -> Path | None:
    """The local folder of `location` (a path or a file:// URL), None for a remote URL."""
    match = SCHEME.match(location)
    if match is None:
        return Path(location)
    if match.group(1) == "file":
        return Path(location[len("file://") :])
    return None


def check_location(value: str) -> str:
    """`value` when it is a usable artifacts location; a ValueError naming the fix otherwise."""
    match = SCHEME.match(value)
    if match is None or local_path(value) is not None:
        return value
    import fsspec

    protocol, rest = match.group(1), value[match.end() :]
    shown = re.sub(r"^([^/@]*)@", "***@", rest)
    if shown != rest:
        raise ValueError(
            f"artifacts: {match.group(0)}{shown!s} carries credentials in the URL; remove them "
            "and give them as the client library reads them (for S3: AWS_ACCESS_KEY_ID and "
            "AWS_SECRET_ACCESS_KEY, or ~/.aws/credentials)"
        )
    if protocol not in fsspec.available_protocols():
        raise ValueError(
            f"artifacts: {value!r} has the unknown scheme {protocol!r}; give {EXAMPLES}"
        )
    try:
        fsspec.get_filesystem_class(protocol)
    except ImportError as exc:
        raise ValueError(
            f"artifacts: {value!r} needs a package that is not installed ({exc}); install it "
            "on the driver and every node (S3: pip install 'reward-sweeper[s3]')"
        ) from None
    if not rest.strip("/"):
        raise ValueError(f"artifacts: {value!r} names no bucket or folder; give {EXAMPLES}")
    return value


class ArtifactError(SweeperError):
    """The artifacts location cannot be read or written from this machine."""


def failure(location: str, what: str, exc: Exception) -> ArtifactError:
    """Why `what` failed at `location`, with the way out (credentials never appear here)."""
    return ArtifactError(
        f"artifacts {location!r}: cannot {what} ({type(exc).__name__}: {exc}); check that the "
        "bucket exists and that this machine has the client's credentials (for S3: "
        "AWS_ACCESS_KEY_ID, AWS_SECRET_ACCESS_KEY, AWS_ENDPOINT_URL or ~/.aws)"
    )


def check_writable(location: str, local_workers: bool = True) -> None:
    """Write and remove a probe object at `location`, so that a missing bucket or credential,
    or a local folder that cannot be made, stops the driver before any trial runs. A local
    folder is probed only where the workers are local (on a cluster it is the nodes')."""
    folder = local_path(location)
    if folder is not None:
        if local_workers:
            _probe_folder(folder.resolve(), location)
        return
    probe = join(location, f".sweeper-probe-{uuid.uuid4().hex[:8]}")
    try:
        fs, path = filesystem(probe)
        fs.pipe_file(path, b"")
        fs.rm_file(path)
    except Exception as exc:
        raise failure(location, "write there", exc) from None


def _probe_folder(folder: Path, location: str) -> None:
    """Write and remove a file in `folder` when it exists, else check that its nearest existing
    parent is a folder this user may create folders in (nothing is made: drivers side by side
    probe the same folder)."""
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    try:
        if not existing.is_dir():
            raise NotADirectoryError(20, "not a folder", str(existing))
        if existing == folder:
            probe = folder / f".sweeper-probe-{uuid.uuid4().hex[:8]}"
            probe.write_bytes(b"")
            probe.unlink()
        elif not os.access(existing, os.W_OK | os.X_OK):
            raise PermissionError(13, "cannot create folders in it", str(existing))
    except OSError as exc:
        raise ArtifactError(
            f"artifacts {location!r}: cannot write there ({exc.strerror or exc}: "
            f"{exc.filename or folder}); give a folder this user can create and write, or an "
            "s3:// location"
        ) from None


def join(location: str, *parts: str) -> str:
    """`location`/`parts`: an absolute local path (Ray workers run elsewhere), or a URL."""
    local = local_path(location)
    if local is not None:
        return str(local.resolve().joinpath(*parts))
    return "/".join([location.rstrip("/"), *parts])


def filesystem(location: str) -> tuple[Any, str]:
    """The fsspec filesystem of `location` and the path within it."""
    import fsspec

    return fsspec.core.url_to_fs(location)


def exists(location: str) -> bool:
    """Whether a file is stored at `location`."""
    local = local_path(location)
    if local is not None:
        return local.is_file()
    fs, path = filesystem(location)
    return bool(fs.isfile(path))


def read_bytes(location: str) -> bytes:
    """The whole file at `location` (FileNotFoundError when it is missing)."""
    local = local_path(location)
    if local is not None:
        return local.read_bytes()
    fs, path = filesystem(location)
    return bytes(fs.cat_file(path))


class TrialFolder:
    """A trial's files: written in `local`, stored at `location` (the same folder when local)."""

    def __init__(self, location: str) -> None:
        self.location = location
        stored = local_path(location)
        self.remote = stored is None
        self.local = Path(tempfile.mkdtemp(prefix="sweeper-trial-")) if stored is None else stored
        self._pushed: dict[str, tuple[int, int]] = {}  # relative name -> (size, mtime) sent

    def url(self, name: str) -> str:
        """Where the file `name` is stored (its local path when the folder is local)."""
        return str(self.local / name) if not self.remote else join(self.location, name)

    def pull(self, *names: str) -> None:
        """Download the stored files or folders `names` that exist (a retried trial)."""
        if self.remote:
            try:
                self._pull(names)
            except Exception as exc:
                raise failure(self.location, f"download {', '.join(names)}", exc) from None

    def _pull(self, names: tuple[str, ...]) -> None:
        fs, root = filesystem(self.location)
        fs.invalidate_cache()
        for name in names:
            remote = f"{root.rstrip('/')}/{name}"
            for path in fs.find(remote) if fs.isdir(remote) else [remote]:
                if fs.isfile(path):
                    target = self.local / path[len(root.rstrip("/")) + 1 :]
                    target.parent.mkdir(parents=True, exist_ok=True)
                    fs.get_file(path, str(target))
                    self._note(target)

    def push(self, *names: str) -> None:
        """Upload the local files or folders `names` that changed since they were last sent."""
        if self.remote:
            try:
                self._push(names)
            except Exception as exc:
                raise failure(self.location, f"upload {', '.join(names)}", exc) from None

    def _push(self, names: tuple[str, ...]) -> None:
        fs, root = filesystem(self.location)
        atomic = bool(OBJECT_STORES & set(_protocols(fs)))
        for name in names:
            top = self.local / name
            files = sorted(p for p in top.rglob("*") if p.is_file()) if top.is_dir() else [top]
            for file in files:
                if not file.is_file() or not self._changed(file):
                    continue
                target = f"{root.rstrip('/')}/{file.relative_to(self.local).as_posix()}"
                if atomic:
                    fs.put_file(str(file), target)
                else:
                    tmp = f"{target}.{uuid.uuid4().hex[:8]}.tmp"
                    fs.put_file(str(file), tmp)
                    fs.mv(tmp, target)
                self._note(file)

    def _changed(self, file: Path) -> bool:
        stat = file.stat()
        return self._pushed.get(str(file)) != (stat.st_size, stat.st_mtime_ns)

    def _note(self, file: Path) -> None:
        stat = file.stat()
        self._pushed[str(file)] = (stat.st_size, stat.st_mtime_ns)

    def close(self) -> None:
        """Remove the local copy of a remote folder (every file is stored by now)."""
        if self.remote:
            shutil.rmtree(self.local, ignore_errors=True)


def _protocols(fs: Any) -> tuple[str, ...]:
    protocol = type(fs).protocol
    return (protocol,) if isinstance(protocol, str) else tuple(protocol)


class FsspecArtifactStore:
    """An Optuna artifact store in a folder of any fsspec filesystem (optuna-dashboard's)."""

    def __init__(self, location: str) -> None:
        self.fs, self.root = filesystem(location)

    def _path(self, artifact_id: str) -> str:
        return f"{self.root.rstrip('/')}/{artifact_id}"

    def open_reader(self, artifact_id: str) -> BinaryIO:
        try:
            return io.BytesIO(self.fs.cat_file(self._path(artifact_id)))
        except FileNotFoundError:
            from optuna.artifacts.exceptions import ArtifactNotFound

            raise ArtifactNotFound(f"artifact {artifact_id} is not in {self.root}") from None

    def write(self, artifact_id: str, content_body: BinaryIO) -> None:
        self.fs.pipe_file(self._path(artifact_id), content_body.read())

    def remove(self, artifact_id: str) -> None:
        self.fs.rm_file(self._path(artifact_id))


def artifact_store(root: str) -> Any:
    """The Optuna artifact store under the artifacts root `root` (created when local)."""
    from optuna.artifacts import FileSystemArtifactStore

    location = join(root, ARTIFACT_STORE)
    local = local_path(location)
    if local is None:
        return FsspecArtifactStore(location)
    local.mkdir(parents=True, exist_ok=True)
    return FileSystemArtifactStore(str(local))


def attach_artifacts(trial: optuna.trial.Trial, files: list[str], artifacts_root: str) -> None:
    """Copy a trial's stored result files into the Optuna artifact store, for optuna-dashboard."""
    from optuna.artifacts import upload_artifact

    store = artifact_store(artifacts_root)
    with tempfile.TemporaryDirectory(prefix="sweeper-attach-") as tmp:
        for location in files:
            local = local_path(location)
            if local is None and exists(location):
                local = Path(tmp) / location.rstrip("/").rsplit("/", 1)[-1]
                local.write_bytes(read_bytes(location))
            if local is not None and local.is_file():
                upload_artifact(artifact_store=store, file_path=str(local), study_or_trial=trial)
