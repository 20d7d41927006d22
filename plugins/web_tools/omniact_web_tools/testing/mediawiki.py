"""A real MediaWiki (Debian's package) on loopback: installed on SQLite with
``maintenance/install.php`` into a scratch folder, pages written with
``maintenance/edit.php``, served by PHP's built-in server. Two servers share
the wiki: one plain (Cite only, so ``rest.php`` is the way in) and one with
TextExtracts (so the Action API's extracts are).

Needs ``apt-get install --no-install-recommends mediawiki php8.2-cli php8.2-cgi
php8.2-sqlite3 micro-httpd`` (micro-httpd only satisfies the package's web
server dependency; nothing is started by it).
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Mapping, Optional

MEDIAWIKI = Path("/usr/share/mediawiki")
APT_PACKAGES = "mediawiki php8.2-cli php8.2-cgi php8.2-sqlite3 micro-httpd"
# The router only names the settings file: the built-in server then runs the
# requested entry point (index.php, api.php, rest.php/...) itself.
_ROUTER = "<?php\ndefine('MW_CONFIG_FILE', getenv('OMNIACT_MW_SETTINGS'));\nreturn false;\n"


@dataclass
class MediaWiki:
    url: str
    proc: subprocess.Popen
    text_extracts: bool


def missing() -> Optional[str]:
    """Why a MediaWiki cannot be started here, or None."""
    if shutil.which("php") is None or not (MEDIAWIKI / "maintenance" / "install.php").exists():
        return f"MediaWiki is not installed: apt-get install --no-install-recommends {APT_PACKAGES}"
    return None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait(port: int, proc: subprocess.Popen, timeout: float = 15) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise RuntimeError(f"php -S exited with {proc.returncode}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return
        except OSError:
            time.sleep(0.05)
    raise RuntimeError(f"MediaWiki did not listen on {port} within {timeout:.0f}s")


def install(folder: Path, pages: Mapping[str, str]) -> Path:
    """A wiki on SQLite in ``folder`` holding ``pages`` (title -> wikitext); returns its LocalSettings.php."""
    (folder / "data").mkdir(parents=True, exist_ok=True)
    subprocess.run(["php", "maintenance/install.php", "--dbtype=sqlite", f"--dbpath={folder / 'data'}",
                    "--dbname=wiki", "--server=http://127.0.0.1", "--scriptpath=", "--lang=en",
                    "--pass=Admin-password-123", f"--confpath={folder}", "Household wiki", "Admin"],
                   cwd=MEDIAWIKI, check=True, capture_output=True, timeout=120)
    settings = folder / "LocalSettings.php"
    with settings.open("a", encoding="utf-8") as fh:
        fh.write("\nwfLoadExtension( 'Cite' );\n")
    for title, text in pages.items():
        subprocess.run(["php", "maintenance/edit.php", "--conf", str(settings), "-s", "test page", title],
                       input=text.encode("utf-8"), cwd=MEDIAWIKI, check=True, capture_output=True, timeout=60)
    (folder / "router.php").write_text(_ROUTER, encoding="utf-8")
    return settings


def serve(folder: Path, settings: Path, *, text_extracts: bool) -> MediaWiki:
    port = _free_port()
    own = folder / f"LocalSettings-{port}.php"
    own.write_text(f"<?php\nrequire {str(settings)!r};\n$wgServer = 'http://127.0.0.1:{port}';\n"
                   + ("wfLoadExtension( 'TextExtracts' );\n" if text_extracts else ""), encoding="utf-8")
    log = open(folder / f"php-{port}.log", "wb")
    proc = subprocess.Popen(["php", "-S", f"127.0.0.1:{port}", "-t", str(MEDIAWIKI), str(folder / "router.php")],
                            stdout=log, stderr=subprocess.STDOUT, env={**os.environ, "OMNIACT_MW_SETTINGS": str(own)})
    try:
        _wait(port, proc)
    except Exception:
        proc.kill()
        raise
    return MediaWiki(f"http://127.0.0.1:{port}", proc, text_extracts)


def running(folder: Path, pages: Mapping[str, str]) -> Iterator[tuple[MediaWiki, MediaWiki]]:
    """(plain wiki, wiki with TextExtracts), both on the same database."""
    settings = install(folder, pages)
    plain = serve(folder, settings, text_extracts=False)
    try:
        extracts = serve(folder, settings, text_extracts=True)
    except Exception:
        plain.proc.kill()
        raise
    try:
        yield plain, extracts
    finally:
        for wiki in (plain, extracts):
            wiki.proc.terminate()
            try:
                wiki.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                wiki.proc.kill()
