"""Message types by name: the rclpy (generated Python) class of a ROS type
name such as ``retrieval_msgs/msg/SubscanSet`` or
``retrieval_msgs/action/ScanRegion_FeedbackMessage``, and a rosbags
typestore that knows this project's interfaces (for the message definitions
a recording embeds and for reading recordings without rclpy)."""
from __future__ import annotations

import importlib
import os
import re
from pathlib import Path

ACTION_PARTS = ("Goal", "Result", "Feedback", "FeedbackMessage", "SendGoal_Request",
                "SendGoal_Response", "GetResult_Request", "GetResult_Response")


class UnknownType(Exception):
    """A type name this Python environment has no class for."""


def python_class(type_name: str):
    """The generated Python class of ``pkg/msg/Name`` or ``pkg/action/Name_Part``."""
    m = re.fullmatch(r"([A-Za-z0-9_]+)/(msg|srv|action)/([A-Za-z0-9_]+)", type_name)
    if not m:
        raise UnknownType(f"'{type_name}' is not a ROS type name (pkg/msg/Name)")
    pkg, kind, name = m.groups()
    try:
        module = importlib.import_module(f"{pkg}.{kind}")
    except ImportError as e:
        raise UnknownType(f"no Python package for {type_name} here ({e})") from None
    if hasattr(module, name):
        return getattr(module, name)
    if kind == "action":
        for part in ACTION_PARTS:
            if name.endswith("_" + part) and hasattr(module, name[: -len(part) - 1]):
                action = getattr(module, name[: -len(part) - 1])
                impl = getattr(action, "Impl", None)
                if part in ("Goal", "Result", "Feedback"):
                    return getattr(action, part)
                if impl is not None and hasattr(impl, part):
                    return getattr(impl, part)
    if kind == "srv":
        for part in ("Request", "Response"):
            if name.endswith("_" + part) and hasattr(module, name[: -len(part) - 1]):
                return getattr(getattr(module, name[: -len(part) - 1]), part)
    raise UnknownType(f"{type_name} is not defined by the installed {pkg}")


def type_name_of(cls) -> str:
    """``pkg/msg/Name`` of a generated Python class."""
    module = cls.__module__.split(".")
    return f"{module[0]}/{module[1]}/{cls.__name__}"


def _interface_dirs() -> list[Path]:
    """Where this project's interface files are: the installed share dirs
    (ament index) first, then the source tree."""
    dirs = []
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(Path(prefix) / "share")
    import sys

    # The ROS wheels lay out a ROS prefix at the venv root.
    dirs.append(Path(sys.prefix) / "share")
    try:
        from ament_index_python.packages import get_package_share_directory

        dirs.append(Path(get_package_share_directory("retrieval_msgs")).parent)
    except Exception:  # noqa: BLE001 - no ament index: the source tree
        pass
    here = Path(__file__).resolve()
    dirs.append(here.parents[3])  # the repository: msgs/ is retrieval_msgs
    return dirs


def _package_dir(pkg: str) -> Path | None:
    for d in _interface_dirs():
        for cand in (d / pkg, d / "msgs" if pkg == "retrieval_msgs" else None,
                     d / "nodes" / "retrieval_tools" / "interfaces" / pkg):
            if cand is not None and (cand / "msg").is_dir():
                return cand
    return None


def _action_types(pkg: str, name: str, text: str) -> dict[str, str]:
    """The message texts of an action's parts, as rosidl derives them."""
    goal, result, feedback = (re.split(r"^---\s*$", text, flags=re.M) + ["", "", ""])[:3]
    base = f"{pkg}/action/{name}"
    return {
        f"{base}_Goal": goal,
        f"{base}_Result": result,
        f"{base}_Feedback": feedback,
        f"{base}_FeedbackMessage": f"unique_identifier_msgs/UUID goal_id\n{base}_Feedback feedback\n",
    }


def _alias(name: str) -> str:
    """An action part's name as a /msg/ name (rosbags generates definitions
    of /msg/ types only)."""
    return name.replace("/action/", "/msg/")


def typestore():
    """A rosbags typestore: ROS 2 Jazzy's standard types plus this
    project's messages and action parts (retrieval_msgs, tf2_msgs)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    add: dict = {}
    for pkg in ("retrieval_msgs",):
        root = _package_dir(pkg)
        if root is None:
            continue
        for f in sorted((root / "msg").glob("*.msg")):
            add.update(get_types_from_msg(f.read_text(), f"{pkg}/msg/{f.stem}"))
        for f in sorted((root / "action").glob("*.action")) if (root / "action").is_dir() else []:
            parts = _action_types(pkg, f.stem, f.read_text())
            for tname, text in parts.items():
                add.update(get_types_from_msg(text, tname))
                # The same under a /msg/ alias, for the definition text.
                add.update(get_types_from_msg(text.replace("/action/", "/msg/"), _alias(tname)))
    store.register(add)
    return store


def definition(store, type_name: str) -> tuple[str, str]:
    """The ros2msg definition text (with its dependencies) and RIHS01 hash
    of a type, as a recording embeds them."""
    if "/action/" in type_name:
        # As rosbag2 does: an action part has no .msg of its own, so the
        # action's IDL (and those it includes) is embedded, encoding ros2idl.
        pkg, _, name = type_name.split("/")
        idl = _idl_definition(f"{pkg}/action/{name.split('_')[0]}")
        alias = _alias(type_name)
        if idl is None:
            msgdef, _ = store.generate_msgdef(alias, ros_version=2)
        else:
            msgdef = idl
        return msgdef, _installed_hash(type_name) or store.hash_rihs01(alias)
    msgdef, _ = store.generate_msgdef(type_name, ros_version=2)
    return msgdef, store.hash_rihs01(type_name)


def _installed_hash(type_name: str) -> str | None:
    """The RIHS01 hash rosidl generated for a type, from the installed
    type description (share/<pkg>/<kind>/<Name>.json)."""
    import json

    pkg, kind, name = type_name.split("/")
    base = name.split("_")[0] if kind == "action" else name
    for d in _interface_dirs():
        f = d / pkg / kind / f"{base}.json"
        if f.is_file():
            try:
                for h in json.loads(f.read_text()).get("type_hashes", []):
                    if h.get("type_name") == type_name:
                        return h.get("hash_string")
            except ValueError:
                return None
    return None


SEPARATOR = "=" * 80


def _idl_definition(root: str) -> str | None:
    """``root`` (pkg/kind/Name) and every IDL it includes, in rosbag2's
    concatenated ros2idl form; None when an IDL file is not installed."""
    done: list[tuple[str, str]] = []
    todo = [root]
    seen = set()
    while todo:
        name = todo.pop(0)
        if name in seen:
            continue
        seen.add(name)
        pkg, kind, base = name.split("/")
        text = None
        for d in _interface_dirs():
            f = d / pkg / kind / f"{base}.idl"
            if f.is_file():
                text = f.read_text()
                break
        if text is None:
            return None
        done.append((name, text))
        todo += [inc[: -len(".idl")] for inc in re.findall(r'#include "([^"]+\.idl)"', text)]
    return "".join(f"{SEPARATOR}\nIDL: {n}\n{t}" for n, t in done)
