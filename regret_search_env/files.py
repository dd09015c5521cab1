"""Writing result files safely: whole or not at all, never through a planted link.

Every file the library writes that a user keeps (policies, bench records' config and summary,
calibration results, elicitation profiles) goes through :func:`write_atomic`, so that a
process killed mid-write leaves the old file or the new one, never half of either, and a
file or symbolic link planted at a predictable temporary name is never opened.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["write_atomic"]


def write_atomic(path: str | Path, data: str | bytes, *, mode: int = 0o644) -> Path:
    """Write ``data`` to ``path`` through a fresh temporary file in the same directory.

    The temporary file is created by :func:`tempfile.mkstemp` (a random name opened with
    ``O_EXCL``: an existing file or symlink is never followed), given ``mode``, then renamed
    over ``path`` with :func:`os.replace` (which replaces a symlink at ``path`` itself, not
    its target). On any error the temporary file is removed and the error propagates.

    Args:
        path: The file to write; its directory must exist.
        data: Text (written as UTF-8) or bytes.
        mode: Permission bits of the result (default ``0o644``; ``0o600`` for personal data).

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    path = Path(path)
    payload = data.encode() if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(payload)
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
