"""Connecting to a Dask scheduler: address checks, TLS security files, the client.

Addresses are checked before anything is started: ``tcp://HOST:PORT`` or
``tls://HOST:PORT`` (``HOST:PORT`` means tcp). A ``tls://`` scheduler needs a
security file (Dask's own :class:`distributed.security.Security` settings, as
YAML)::

    tls_ca_file: /etc/dask/ca.pem          # the CA that signed the cluster's certificates
    tls_client_cert: /etc/dask/client.pem  # this machine's certificate (may also hold the key)
    tls_client_key: /etc/dask/client.key
    require_encryption: true

The file is read like every configuration (bounded UTF-8 text, strict YAML,
duplicate keys refused); unknown keys are refused with the nearest known key,
and every file it names must be a readable regular file. Errors are
:class:`~antenna_drake.sweep.errors.SweepSpecError` of the field ``scheduler``
or ``security``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import logging
import os
import re
import stat
from pathlib import Path

from antenna_drake.config.validation import ConfigError
from antenna_drake.config.yaml_io import parse_mapping, read_config_text
from antenna_drake.sweep.errors import SweepSpecError

SCHEMES = ("tcp", "tls")
#: Keys of a security file: Dask's ``Security`` settings (``extra_conn_args`` excepted).
SECURITY_KEYS = ("require_encryption", "tls_ca_file", "tls_ciphers", "tls_min_version", "tls_max_version",
                 "tls_client_cert", "tls_client_key", "tls_scheduler_cert", "tls_scheduler_key",
                 "tls_worker_cert", "tls_worker_key")
_FILE_KEYS = tuple(k for k in SECURITY_KEYS if k.endswith(("_file", "_cert", "_key")))
_HOST = r"(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.-]{0,252}[A-Za-z0-9])?)"


@dataclasses.dataclass(frozen=True)
class SchedulerAddress:
    """A scheduler to connect to, with how long every wait for it may take (s): what ``scheduler=`` of the
    sweep engine accepts besides an address string and a ``distributed.Client``, so that a caller's
    ``--timeout-s`` reaches the connection through layers that only pass ``scheduler`` on."""

    address: str
    security: str | Path | dict | None = None
    timeout_s: float = 60.0


def check_address(address: str) -> tuple[str, str]:
    """(scheme, normalised address) of a scheduler address; SweepSpecError ``scheduler`` otherwise."""
    text = str(address)
    if not text.strip():
        raise SweepSpecError("scheduler", " is empty; give the scheduler's address, e.g. tcp://10.0.0.5:8786")
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    if scheme not in SCHEMES:
        raise SweepSpecError("scheduler", f" {text!r}: the scheme '{scheme}' is not supported (supported: "
                                          f"{', '.join(s + '://' for s in SCHEMES)})")
    m = re.fullmatch(rf"({_HOST}):(\d{{1,5}})", rest)
    if not m or not 1 <= int(m.group(2)) <= 65535:
        raise SweepSpecError("scheduler", f" {text!r} is not a scheduler address of the form {scheme}://HOST:PORT "
                                          "(PORT in [1, 65535]), e.g. tcp://10.0.0.5:8786")
    return scheme, f"{scheme}://{rest}"


def load_security(path: str | Path) -> dict:
    """The settings of a security file, checked (see the module docstring)."""
    try:
        data = parse_mapping(read_config_text(path, "security file"), f"security file {path}")
    except ConfigError as e:
        raise SweepSpecError("security", f": {e}") from None
    out = {}
    for key, value in data.items():
        if key not in SECURITY_KEYS:
            close = difflib.get_close_matches(str(key), SECURITY_KEYS, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise SweepSpecError("security", f" {path}: unknown key '{key}'{hint} (allowed: {', '.join(SECURITY_KEYS)})")
        if key == "require_encryption":
            if not isinstance(value, bool):
                raise SweepSpecError("security", f" {path}: require_encryption = {value!r} must be true or false")
        elif key in ("tls_min_version", "tls_max_version"):
            if value not in (1.2, 1.3):
                raise SweepSpecError("security", f" {path}: {key} = {value!r} must be 1.2 or 1.3")
        elif not isinstance(value, str) or not value.strip():
            raise SweepSpecError("security", f" {path}: {key} = {value!r} must be a non-empty string")
        if key in _FILE_KEYS:
            p = Path(value).expanduser()
            if not p.is_absolute():
                p = Path(path).parent / p
            try:
                st = os.stat(p)
                ok = stat.S_ISREG(st.st_mode) and os.access(p, os.R_OK)
            except OSError:
                raise SweepSpecError("security", f" {path}: {key}: no such file {p}") from None
            if not ok:
                raise SweepSpecError("security", f" {path}: {key}: {p} is not a readable regular file")
            value = str(p)
        out[key] = value
    return out


def make_security(settings: dict):
    import ssl

    from distributed.security import Security

    kw = dict(settings)
    for k in ("tls_min_version", "tls_max_version"):
        if k in kw:
            kw[k] = ssl.TLSVersion.TLSv1_3 if kw[k] == 1.3 else ssl.TLSVersion.TLSv1_2
    return Security(**kw)


def check_scheduler(address: str, security: str | Path | dict | None) -> tuple[str, dict | None]:
    """Check an address and its security file together (before any work); (address, settings)."""
    scheme, addr = check_address(address)
    settings = load_security(security) if isinstance(security, (str, Path)) else security
    if scheme == "tls":
        if settings is None:
            raise SweepSpecError("scheduler", f" {address}: a tls:// scheduler needs a security file (--security "
                                              "FILE.yaml with tls_ca_file, tls_client_cert and tls_client_key)")
        missing = [k for k in ("tls_ca_file", "tls_client_cert") if k not in settings]
        if missing:
            raise SweepSpecError("security", f": a tls:// scheduler needs {' and '.join(missing)}")
    elif settings is not None:
        raise SweepSpecError("security", f": applies to tls:// schedulers; {address} is a plain tcp:// address "
                                         "(give its tls:// address or leave --security out)")
    return addr, settings


@contextlib.contextmanager
def quiet_distributed(restore: bool = True):
    """Silence Dask's own log lines (the sweep reports failures in one line of its own).

    ``restore=False`` keeps them silent after the block (a command that ends right after: the
    client's tasks cancelled on a failure are otherwise reported by asyncio at exit).
    """
    import distributed  # noqa: F401  (creates its loggers, whose levels are set here)

    names = ["distributed", "tornado", "asyncio"]
    names += [n for n in logging.root.manager.loggerDict if n.startswith(("distributed.", "tornado."))]
    loggers = [logging.getLogger(n) for n in names]
    old = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, lv in zip(loggers, old):
            if restore:
                lg.setLevel(lv)


def silence_half_built_clients() -> None:
    """Keep a ``distributed.Client`` whose connection failed from printing a traceback when it is collected.

    Such a client's ``__del__`` tries to close a connection that never existed and reports the timeout as an
    "Exception ignored in Client.__del__" traceback, after the one line that already said why the connection
    failed (a ``tls://`` address of a plain scheduler). Other unraisable exceptions keep Python's handling.
    """
    import sys

    previous = sys.unraisablehook
    if getattr(previous, "antenna_drake", False):
        return

    def hook(unraisable):
        where = getattr(unraisable.object, "__qualname__", "")
        module = getattr(unraisable.object, "__module__", "") or ""
        if where == "Client.__del__" and module.startswith("distributed"):
            return
        previous(unraisable)

    hook.antenna_drake = True  # type: ignore[attr-defined]
    sys.unraisablehook = hook


def connect(address: str, settings: dict | None, timeout_s: float):
    """A ``distributed.Client`` on ``address``; SweepSpecError ``scheduler`` when it cannot connect.

    The whole connection (TCP, TLS and Dask's handshake) is bounded by ``timeout_s``: a scheduler address
    that accepts connections but never answers is refused after that time. The attempt runs in a daemon
    thread, which is abandoned when it does not finish in time.
    """
    import threading

    from distributed import Client

    box: dict = {}
    timeout = max(1.0, min(float(timeout_s), 30.0))
    silence_half_built_clients()

    def attempt():
        try:
            box["client"] = Client(address, timeout=f"{timeout}s", set_as_default=False,
                                   security=make_security(settings) if settings else None)
        except BaseException as e:  # noqa: BLE001 - handed to the waiting thread
            box["error"] = e
        if box.get("abandoned") and "client" in box:
            with contextlib.suppress(Exception):
                box["client"].close(timeout=1)

    t = threading.Thread(target=attempt, name="antenna-drake-dask-connect", daemon=True)
    t.start()
    t.join(float(timeout_s))
    if t.is_alive():
        box["abandoned"] = True
        raise SweepSpecError("scheduler", f" {address}: the dask scheduler did not answer within {float(timeout_s):g} "
                                          "s (--timeout-s); is it a Dask scheduler, and is it running?")
    e = box.get("error")
    if isinstance(e, (OSError, TimeoutError, ValueError, TypeError)):
        raise SweepSpecError("scheduler", f" {address}: cannot reach the dask scheduler "
                                          f"({' '.join(str(e).split()) or type(e).__name__})") from None
    if e is not None:
        raise e
    return box["client"]
