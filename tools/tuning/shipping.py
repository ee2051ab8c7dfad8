"""Dask workers that share no file system with the client: the code, the master binary and the
FMUs travel through Dask.

* The code: :func:`ship_code` zips the `tools` package (tools/__init__.py, tools/cftsync,
  tools/tuning; Python files only) and hands it to ``Client.upload_file``, which puts the zip
  on every worker's ``sys.path`` (workers that join later get it too).
* The files: :func:`ship` reads the Rust master (`cft-cosim`) and the two FMUs once on the
  client, compresses them into one :class:`Bundle` keyed by the SHA-256 of their contents and
  scatters it to every worker (``broadcast=True``): each worker holds one copy, whatever the
  number of tasks.
* On a worker, :func:`unpack` writes the bundle into a per-worker cache,
  ``$CFT_CACHE_DIR`` or ``<tempdir>/cft-sync-cache``, under ``<content hash>/`` (the binary as
  ``cft-cosim``, mode 0755, the FMUs under ``fmus/``), once per hash: a later task or a
  later sweep with the same files finds it there. A half-written entry is never used (each
  entry is written into a temporary folder and renamed into place).

The worker machine must be able to run the binary: the same OS and architecture as the
client's, and the shared libraries the master links (``ldd target/release/cft-cosim``).
"""

from __future__ import annotations

import hashlib
import io
import os
import pathlib
import shutil
import tempfile
import zipfile
import zlib
from dataclasses import dataclass
from typing import Any

from ..cftsync import paths

COSIM_NAME = "cft-cosim"


@dataclass(frozen=True)
class Bundle:
    """The master binary and the FMUs as compressed bytes, with the hash of their contents."""

    key: str
    #: file name -> zlib-compressed bytes; "cft-cosim" and "fmus/<name>.fmu".
    files: dict[str, bytes]


def make_bundle(cosim: str | os.PathLike, fmus: str | os.PathLike) -> Bundle:
    """Read the binary and the two FMUs of folder `fmus` into a Bundle (on the client)."""
    sources = {COSIM_NAME: pathlib.Path(cosim)}
    for name in paths.FMU_FILES.values():
        sources[f"fmus/{name}"] = pathlib.Path(fmus) / name
    digest = hashlib.sha256()
    files = {}
    for name, path in sources.items():
        if not path.is_file():
            raise FileNotFoundError(f"{path}: needed on the workers, not found here")
        data = path.read_bytes()
        digest.update(name.encode() + b"\0" + hashlib.sha256(data).digest())
        files[name] = zlib.compress(data, 6)
    return Bundle(digest.hexdigest()[:32], files)


def cache_root() -> pathlib.Path:
    given = os.environ.get("CFT_CACHE_DIR")
    return pathlib.Path(given) if given else pathlib.Path(tempfile.gettempdir()) / "cft-sync-cache"


def unpack(bundle: Bundle) -> tuple[str, str]:
    """(binary path, FMU folder) of `bundle` in this machine's cache, written on first use."""
    root = cache_root()
    dest = root / bundle.key
    if not (dest / COSIM_NAME).is_file():
        root.mkdir(parents=True, exist_ok=True)
        tmp = pathlib.Path(tempfile.mkdtemp(prefix=f".{bundle.key}-", dir=root))
        try:
            for name, blob in bundle.files.items():
                path = tmp / name
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(zlib.decompress(blob))
            (tmp / COSIM_NAME).chmod(0o755)
            try:
                tmp.rename(dest)
            except OSError:
                if not (dest / COSIM_NAME).is_file():  # not another task's complete entry
                    raise
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    return str(dest / COSIM_NAME), str(dest / "fmus")


def code_zip() -> bytes:
    """The `tools` package (its Python files) as a zip archive."""
    tools = paths.REPO / "tools"
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(tools / "__init__.py", "tools/__init__.py")
        for sub in ("cftsync", "tuning"):
            for path in sorted((tools / sub).rglob("*.py")):
                z.write(path, (pathlib.Path("tools") / path.relative_to(tools)).as_posix())
    return buf.getvalue()


def ship_code(client: Any) -> None:
    """Put the `tools` package on every worker's sys.path (Client.upload_file of a zip)."""
    data = code_zip()
    key = hashlib.sha256(data).hexdigest()[:16]
    with tempfile.TemporaryDirectory(prefix="cft_ship_") as tmp:
        path = pathlib.Path(tmp) / f"cft_tools_{key}.zip"
        path.write_bytes(data)
        client.upload_file(str(path))


_SHIPPED: dict[tuple[str, str], Any] = {}


def ship(client: Any, cosim: str | os.PathLike, fmus: str | os.PathLike) -> Any:
    """Ship the code (:func:`ship_code`) and the files; a Future of the Bundle, which every
    worker holds. Once per client and content: later calls return the same Future."""
    bundle = make_bundle(cosim, fmus)
    key = (client.id, bundle.key)
    if key not in _SHIPPED:
        ship_code(client)
        _SHIPPED[key] = client.scatter(bundle, broadcast=True)
    return _SHIPPED[key]
