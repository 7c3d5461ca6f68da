"""FMUs named by their content, "sha256:<hex>", in a cache folder of this machine: the Dask worker
plugin (``shipping``) stores them there and a task (``task``) opens them from there by name, so the
workers need no shared file system."""

from __future__ import annotations

import hashlib
import os
import tempfile

#: Prefix of an FMU named by its content.
SHA_PREFIX = "sha256:"


def content_name(blob: bytes) -> str:
    """The name of an FMU's bytes: "sha256:<hex>"."""
    return SHA_PREFIX + hashlib.sha256(blob).hexdigest()


def cache_path(name: str) -> str:
    """Where the FMU named `name` is, or goes, in this machine's cache."""
    folder = os.path.join(tempfile.gettempdir(), "manipulator_fd_campaign")
    os.makedirs(folder, exist_ok=True)
    return os.path.join(folder, f"{name[len(SHA_PREFIX):]}.fmu")


def store(blob: bytes) -> str:
    """Put an FMU's bytes into the cache (once) and return its path."""
    path = cache_path(content_name(blob))
    if not os.path.exists(path):  # a unique temporary name: threads of one worker race here
        fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            f.write(blob)
        os.replace(tmp, path)
    return path


def fmu_file(source: str) -> str:
    """The path of an FMU given as a path or by its content name (then it must be in the cache)."""
    if not source.startswith(SHA_PREFIX):
        return source
    path = cache_path(source)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{source}: not in this machine's cache (the FmuShipping plugin stores it there)")
    return path
