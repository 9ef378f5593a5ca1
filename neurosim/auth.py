"""Who may join a distributed run, and what each may do: per-run credentials and
the Zenoh access-control list that goes with them.

Authentication is Zenoh's own user–password scheme (``transport/auth/usrpwd``):
a listener admits a link only when the connecting session proves it knows a
password of the listener's dictionary file (a challenge–response; the password
itself is not sent). Authorisation is Zenoh's access control
(``access_control``, default deny) by authenticated user name, with one role per
user:

- a **node** (user = the node's name) may publish its own groups' outputs, its own
  progress and liveliness token and its watched arrays, may subscribe to and
  query anything of its run, and answers queries on its own keys;
- the **operator** may send every control command (``status``, ``stop``,
  ``save``, ``param``, ``watch``) and read watched arrays;
- the **viewer** may only ask ``status`` and ``watch``, and read watched arrays;
- the operator and the viewer publish nothing.

Every node holds the run's dictionary (it must check the others), so the
passwords prove membership of the run, not which node a member is: a node's
machine is trusted with the run. For identities that one compromised machine
cannot borrow, give each node its own certificate (mutual TLS, through
``--zenoh-config``) and write the access-control subjects by certificate name.

:func:`write_credentials` writes one JSON file per user (a Zenoh configuration
fragment, read with ``--auth FILE``) and the dictionary, in a folder only its
owner can read; ``neurosim launch`` makes a fresh set for every run.
"""
from __future__ import annotations

import ipaddress
import json
import os
import secrets
from pathlib import Path

from .errors import SpecError

OPERATOR, VIEWER = "operator", "viewer"
DICTIONARY = "users.txt"
# what the viewer may ask (read-only); the operator may ask every command
VIEWER_COMMANDS = ("status", "watch", "describe")
OPERATOR_COMMANDS = ("stop", "save", "param")
_WRITES = ["put", "delete", "declare_queryable", "liveliness_token"]


def access_control(placement: dict[str, tuple[str, ...]], prefix: str) -> dict:
    """The access-control list of a run under ``prefix`` (``neurosim/NET/RUN``;
    ``RUN`` may be ``*``) for the nodes of ``placement``, the operator and the viewer.

    Zenoh learns the user name of a link on the side that accepted it (the opener
    does not authenticate the listener by name, though it refuses one without the
    run's dictionary), so the list denies by role what a user may not do and allows
    the rest: every link of a run is authenticated, and a link whose user name is
    not known is one this node opened to another holder of the dictionary."""
    rules, subjects, policies = [], [], []

    def deny(rid, messages, keys):
        rules.append({"id": rid, "permission": "deny", "flows": ["ingress"], "messages": list(messages),
                      "key_exprs": list(keys)})
        return rid

    for node, groups in placement.items():
        others = [g for n, gs in placement.items() if n != node for g in gs]
        other_nodes = [n for n in placement if n != node]
        keys = [f"{prefix}/{g}/**" for g in others] + [f"{prefix}/_node/{n}/**" for n in other_nodes]
        subjects.append({"id": f"node_{node}", "usernames": [node]})
        if keys:   # a node writes only its own groups' outputs and its own node keys
            policies.append({"subjects": [f"node_{node}"], "rules": [deny(f"{node}_not_others", _WRITES, keys)]})
    no_writes = deny("clients_read_only", _WRITES, ["**"])
    subjects.append({"id": OPERATOR, "usernames": [OPERATOR]})
    policies.append({"subjects": [OPERATOR], "rules": [no_writes]})
    subjects.append({"id": VIEWER, "usernames": [VIEWER]})
    policies.append({"subjects": [VIEWER], "rules": [
        no_writes, deny("viewer_no_control", ["query"], [f"{prefix}/_node/*/ctl/{c}" for c in OPERATOR_COMMANDS])]})
    return {"enabled": True, "default_permission": "allow", "rules": rules, "subjects": subjects,
            "policies": policies}


def write_credentials(folder: Path, placement: dict[str, tuple[str, ...]], prefix: str) -> dict[str, Path]:
    """Fresh random passwords for every node, the operator and the viewer, written
    to ``folder`` (created, owner-only; an existing non-empty folder is refused so
    that nothing is overwritten). Returns {user: its ``--auth`` file}."""
    folder = Path(folder)
    if folder.exists() and any(folder.iterdir()):
        raise SpecError(f"{folder}: exists and is not empty (credentials are never overwritten)")
    folder.mkdir(parents=True, exist_ok=True, mode=0o700)
    os.chmod(folder, 0o700)
    users = [*placement, OPERATOR, VIEWER]
    clash = {OPERATOR, VIEWER} & set(placement)
    if clash:
        raise SpecError(f"placement: node name {sorted(clash)[0]!r} is reserved for a control role")
    passwords = {u: secrets.token_urlsafe(24) for u in users}
    dictionary = folder / DICTIONARY
    _write_private(dictionary, "".join(f"{u}:{p}\n" for u, p in passwords.items()))
    acl = access_control(placement, prefix)
    files = {}
    for u in users:
        conf = {"user": u, "password": passwords[u]}
        if u in placement:   # a node also admits the others, and enforces the roles
            # beside this file (a relative path: the folder can be copied to the node's machine)
            conf.update(dictionary_file=DICTIONARY, access_control=acl)
        files[u] = folder / f"{u}.json"
        _write_private(files[u], json.dumps(conf, indent=1))
    return files


def _write_private(path: Path, text: str) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(text)


def read_auth(path) -> dict:
    """An ``--auth`` file, checked: {user, password[, dictionary_file, access_control]}."""
    p = Path(path)
    try:
        conf = json.loads(p.read_text())
    except FileNotFoundError:
        raise SpecError(f"--auth {p}: file not found (make one with: neurosim auth NET -o DIR)") from None
    except (OSError, ValueError) as e:
        raise SpecError(f"--auth {p}: not a credentials file ({e})") from None
    if not isinstance(conf, dict) or not all(isinstance(conf.get(k), str) and conf[k] for k in ("user", "password")):
        raise SpecError(f"--auth {p}: expected a JSON object with 'user' and 'password' (see neurosim auth)")
    extra = set(conf) - {"user", "password", "dictionary_file", "access_control"}
    if extra:
        raise SpecError(f"--auth {p}: unexpected field {sorted(extra)[0]!r}")
    if "dictionary_file" in conf:   # (relative to the credentials file)
        d = p.parent / conf["dictionary_file"]
        if not d.is_file():
            raise SpecError(f"--auth {p}: its dictionary_file {d} is not a file (copy it beside {p.name})")
        conf["dictionary_file"] = str(d.resolve())
    if "access_control" in conf and not isinstance(conf["access_control"], dict):
        raise SpecError(f"--auth {p}: access_control must be an object")
    if os.name == "posix" and p.stat().st_mode & 0o077:
        raise SpecError(f"--auth {p}: readable by other users (chmod 600 {p})")
    return conf


# ----------------------------------------------------------- exposure
def _host(endpoint: str) -> str:
    """The host of a Zenoh endpoint ``proto/host:port[?…][#…]`` (brackets removed)."""
    addr = endpoint.split("/", 1)[-1].split("?", 1)[0].split("#", 1)[0]
    if addr.startswith("["):
        return addr[1:addr.find("]")]
    return addr.rsplit(":", 1)[0]


def is_loopback(endpoint: str) -> bool:
    host = _host(endpoint)
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:      # a host name: it may resolve anywhere
        return False


def authenticated_endpoints(conf_json: dict, endpoints: list[str]) -> list[str]:
    """The endpoints of ``endpoints`` on which a peer must authenticate under this
    Zenoh configuration: all of them with a user–password dictionary, the TLS/QUIC
    ones with mutual TLS."""
    usrpwd = (conf_json.get("transport") or {}).get("auth", {}).get("usrpwd") or {}
    if usrpwd.get("dictionary_file"):
        return list(endpoints)
    tls = (conf_json.get("transport") or {}).get("link", {}).get("tls") or {}
    if tls.get("enable_mtls") and tls.get("root_ca_certificate"):
        return [e for e in endpoints if e.split("/", 1)[0] in ("tls", "quic")]
    return []


def check_exposure(listen: list[str], connect: list[str], conf_json: dict, insecure: bool) -> list[str]:
    """Refuse an unauthenticated endpoint off loopback (unless ``insecure``);
    returns the unauthenticated loopback endpoints (for a warning)."""
    safe = set(authenticated_endpoints(conf_json, [*listen, *connect]))
    exposed = [e for e in [*listen, *connect] if e not in safe and not is_loopback(e)]
    if exposed and not insecure:
        raise SpecError(f"endpoint {exposed[0]} is not on loopback and nobody would have to authenticate "
                        f"on it: give --auth FILE (neurosim auth NET -o DIR) or a --zenoh-config with "
                        f"mutual TLS, or --insecure to accept any peer that reaches it")
    return [e for e in [*listen, *connect] if e not in safe and is_loopback(e)]
