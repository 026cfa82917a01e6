#!/usr/bin/env python3
"""This machine's pip configuration, made usable inside a `docker build --network host`.

Reads the configuration pip uses here (`python3 -m pip config list`: config files and PIP_* variables)
and writes, into OUT (a git-ignored folder; nothing of it is committed):

- ``pip.conf``: the same settings, with the CA bundle and the constraints file renamed to the build's
  secret mounts (``/run/secrets/pipcert``, ``/run/secrets/pipconstraints``) and every local index or
  find-links folder (``file:///opt/pypi/simple``, ``/opt/wheels``) rewritten to ``http://127.0.0.1:PORT/...``;
- ``cert.pem``, ``constraints.txt``: copies of the files the configuration names;
- ``serve/``: symlinks to those local folders, served read-only on 127.0.0.1:PORT while the build runs.

Then it serves ``serve/`` on loopback until it is terminated (``--no-serve``: write and exit). The build
reaches the server through the host network (`--network host`), so the wheels on this disk (among them
the CPU build of torch) are used in place, without copying gigabytes into the build context.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import http.server
import os
import shutil
import signal
import subprocess
import sys
import urllib.parse
from pathlib import Path

SECRET_DIR = "/run/secrets"
LIST_KEYS = ("index-url", "extra-index-url", "find-links")
SCALAR_KEYS = ("default-timeout", "timeout", "retries", "disable-pip-version-check", "prefer-binary")


def effective_config(python: str) -> dict[str, str]:
    """pip's merged configuration: later scopes override earlier ones, environment variables last."""
    out = subprocess.run([python, "-m", "pip", "config", "list"], capture_output=True, text=True, check=True).stdout
    config: dict[str, str] = {}
    env: dict[str, str] = {}
    for line in out.splitlines():
        if "=" not in line:
            continue
        name, value = line.split("=", 1)
        value = value.strip().strip("'\"")
        scope, _, key = name.rpartition(".")
        if scope == ":env:":
            env[key] = value
        elif scope in ("global", "install", "download"):
            config[key] = value
    config.update(env)
    if "timeout" in config and "default-timeout" in config:
        del config["timeout"]
    return config


def local_path(location: str) -> Path | None:
    """The folder behind a file: URL or an absolute path, None for remote locations."""
    if location.startswith("file://"):
        return Path(urllib.parse.unquote(urllib.parse.urlparse(location).path))
    if location.startswith("/"):
        return Path(location)
    return None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, type=Path, help="folder to write pip.conf, cert.pem, ... into")
    ap.add_argument("--python", default=sys.executable, help="the Python whose pip configuration is read")
    ap.add_argument("--port", type=int, default=0, help="loopback port to serve on (0: a free one)")
    ap.add_argument("--no-serve", action="store_true", help="write the files and exit")
    args = ap.parse_args()

    config = effective_config(args.python)
    out: Path = args.out
    if out.exists():
        shutil.rmtree(out)
    serve = out / "serve"
    serve.mkdir(parents=True)

    server = http.server.ThreadingHTTPServer(
        ("127.0.0.1", args.port),
        functools.partial(_QuietHandler, directory=str(serve)),
    )
    base = f"http://127.0.0.1:{server.server_address[1]}"

    roots: dict[Path, None] = {}

    def to_http(location: str, is_index: bool) -> str:
        path = local_path(location)
        if path is None:
            return location
        if not path.is_dir():
            print(f"pip_build_config: {location} is not a folder here: left out", file=sys.stderr)
            return ""
        # An index's pages link to ../../files/...: serve the folder above a simple/ index.
        roots[path.parent if is_index else path] = None
        return base + str(path).rstrip("/") + "/"

    lines = ["[global]"]
    if cert := config.get("cert"):
        shutil.copyfile(cert, out / "cert.pem")
        lines.append(f"cert = {SECRET_DIR}/pipcert")
    constraints = [c for c in config.get("constraint", "").split() if c]
    if constraints:
        with (out / "constraints.txt").open("w") as f:
            for c in constraints:
                f.write(f"# from {c}\n" + Path(c).read_text() + "\n")
        lines.append(f"constraint = {SECRET_DIR}/pipconstraints")
    served = False
    for key in LIST_KEYS:
        if key not in config:
            continue
        values = [to_http(v, key.endswith("index-url")) for v in config[key].split()]
        served |= any(v.startswith(base) for v in values)
        values = [v for v in values if v]
        if values:
            lines.append(f"{key} = " + " ".join(values))
    trusted = config.get("trusted-host", "").split() + (["127.0.0.1"] if served else [])
    if trusted:
        lines.append("trusted-host = " + " ".join(trusted))
    for key in SCALAR_KEYS:
        if key in config:
            lines.append(f"{key} = {config[key]}")

    # serve/<real path> -> real path; a root inside another root is already reachable through it.
    for root in sorted(roots, key=lambda p: len(p.parts)):
        if any(root.is_relative_to(r) for r in roots if r != root):
            continue
        link = serve / root.relative_to("/")
        link.parent.mkdir(parents=True, exist_ok=True)
        os.symlink(root, link)
    (out / "pip.conf").write_text("\n".join(lines) + "\n")
    print("\n".join(lines), flush=True)
    if args.no_serve or not served:
        server.server_close()
        (out / "ready").write_text("")
        return 0
    (out / "ready").write_text(base + "\n")
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    with contextlib.suppress(KeyboardInterrupt):
        server.serve_forever()
    return 0


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # a line per wheel, and a 404 per project not on this disk
        pass


if __name__ == "__main__":
    sys.exit(main())
