"""mkdocs hooks of the docs site: KaTeX served from the site itself, and the CLI reference kept current.

**Math.** ``pymdownx.arithmatex`` (generic mode) leaves ``$…$`` and ``$$…$$`` in the pages as
``<span class="arithmatex">`` / ``<div class="arithmatex">``; KaTeX's auto-render typesets them in
the browser. KaTeX comes from the npm registry, through npm (``npm pack katex@KATEX_VERSION``), once
per checkout: the package's integrity (sha512, pinned below) is checked, and its script, style sheet,
auto-render extension and woff2 fonts are kept in ``out/katex-<version>/`` (git-ignored). The hook
adds them to the site as ``assets/katex/…``: a page loads nothing from another host, neither at
build time (after the first) nor at page view. ``ACS_KATEX_DIR`` may name a folder that already
holds them (``katex.min.js``, ``katex.min.css``, ``contrib/auto-render.min.js``, ``fonts/``) for a
machine without npm.

**CLI reference.** ``docs/cli.md`` is :func:`acs.cli.reference_markdown` — every parser's
``--help``, below the page's hand-written part — and the build fails when the committed page is not
current (``tests/test_reader.py`` checks the same; ``python -m acs.cli --reference docs/cli.md``
rewrites it).
"""
from __future__ import annotations

import base64
import hashlib
import io
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
#: the KaTeX release the site ships, and its npm integrity (``npm view katex@<version> dist.integrity``)
KATEX_VERSION = "0.16.22"
KATEX_INTEGRITY = "sha512-XCHRdUw4lf3SKBaJe4EvgqIuWwkPSo9XoeO8GjQW94Bp7TWv9hNhzZjZ+OH9yf1UmLygb7DIT5GSFQiyt16zYg=="
#: the files of the package's dist/ the site needs (fonts: the woff2 ones, which every current browser reads)
KATEX_FILES = ("katex.min.js", "katex.min.css", "contrib/auto-render.min.js")
#: where the site serves them
KATEX_URL_DIR = "assets/katex"


class KatexError(RuntimeError):
    """KaTeX could not be fetched or is not what was pinned."""


def katex_dir() -> Path:
    """The folder with KaTeX's files: ``ACS_KATEX_DIR``, else ``out/katex-<version>/`` (fetched once)."""
    given = os.environ.get("ACS_KATEX_DIR")
    if given:
        folder = Path(given)
        missing = [f for f in KATEX_FILES if not (folder / f).is_file()]
        if missing or not any((folder / "fonts").glob("*.woff2")):
            raise KatexError(f"ACS_KATEX_DIR={given}: missing {', '.join(missing) or 'fonts/*.woff2'}")
        return folder
    folder = ROOT / "out" / f"katex-{KATEX_VERSION}"
    if all((folder / f).is_file() for f in KATEX_FILES) and any((folder / "fonts").glob("*.woff2")):
        return folder
    _fetch(folder)
    return folder


def _fetch(folder: Path) -> None:
    npm = shutil.which("npm")
    if npm is None:
        raise KatexError("the docs' math needs KaTeX: install npm (it fetches katex from the npm registry) "
                         "or set ACS_KATEX_DIR to a folder with KaTeX's dist files")
    with tempfile.TemporaryDirectory(prefix="acs-katex-") as tmp:
        proc = subprocess.run([npm, "pack", f"katex@{KATEX_VERSION}", "--silent", "--pack-destination", tmp],
                              capture_output=True, text=True, timeout=300, cwd=tmp)
        tarballs = list(Path(tmp).glob("katex-*.tgz"))
        if proc.returncode != 0 or len(tarballs) != 1:
            raise KatexError(f"npm pack katex@{KATEX_VERSION} failed: {proc.stderr.strip()[-500:]}")
        data = tarballs[0].read_bytes()
    digest = "sha512-" + base64.b64encode(hashlib.sha512(data).digest()).decode()
    if digest != KATEX_INTEGRITY:
        raise KatexError(f"katex@{KATEX_VERSION}: integrity {digest} is not the pinned {KATEX_INTEGRITY}")
    # a staging folder of this build's own: two builds fetching at once (parallel tests) never share one
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=folder.name + ".tmp-", dir=folder.parent))
    with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
        for member in tar.getmembers():
            rel = member.name.removeprefix("package/dist/")
            if rel == member.name or not member.isfile():
                continue
            if rel in KATEX_FILES or (rel.startswith("fonts/") and rel.endswith(".woff2") and "/" not in rel[6:]):
                target = staging / rel
                target.parent.mkdir(parents=True, exist_ok=True)
                src = tar.extractfile(member)
                assert src is not None  # a regular file (checked above)
                target.write_bytes(src.read())
    try:
        staging.rename(folder)  # atomic; where another build put a complete copy first, that one stays
    except OSError:
        shutil.rmtree(staging, ignore_errors=True)
        if not all((folder / f).is_file() for f in KATEX_FILES):
            raise


def katex_files(folder: Path) -> list[str]:
    """The paths (relative to ``folder``) the site serves under :data:`KATEX_URL_DIR`."""
    fonts = sorted(p.relative_to(folder).as_posix() for p in (folder / "fonts").glob("*.woff2"))
    return [*KATEX_FILES, *fonts]


# ------------------------------------------------------------------------------ the mkdocs hooks


_KATEX: dict[str, Path] = {}  # the folder on_config found, for on_files


def on_config(config: Any) -> Any:
    from mkdocs.exceptions import PluginError

    try:
        _KATEX["dir"] = katex_dir()
    except KatexError as exc:
        raise PluginError(str(exc)) from None
    return config


def on_files(files: Any, config: Any) -> Any:
    from mkdocs.structure.files import File

    folder = _KATEX["dir"]
    for rel in katex_files(folder):
        files.append(File.generated(config, f"{KATEX_URL_DIR}/{rel}", abs_src_path=str(folder / rel)))
    return files


def on_pre_build(config: Any) -> None:  # noqa: ARG001 (mkdocs' signature)
    from mkdocs.exceptions import PluginError

    if str(ROOT) not in sys.path:  # the checkout's acs, as mkdocstrings reads it (paths: [.])
        sys.path.insert(0, str(ROOT))
    from acs.cli import REFERENCE_MARKER, reference_markdown

    page = ROOT / "docs" / "cli.md"
    text = page.read_text(encoding="utf-8") if page.is_file() else ""
    if text.split(REFERENCE_MARKER + "\n", 1)[-1] != reference_markdown():
        raise PluginError("docs/cli.md is not the current CLI reference: "
                          "run 'python -m acs.cli --reference docs/cli.md'")
