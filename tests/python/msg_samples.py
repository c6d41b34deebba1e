"""The deterministic sample of every field of a ROS message, from a seed.

The same rule as the Rust `retrieval_msgs::Sample` (msgs/src/sample.rs), so
one side can fill a message and the other check it field by field.
"""
import importlib
import re

SEED_MODULUS = 1_000_003
INT_MOD = {
    "int8": 100, "uint8": 200, "int16": 30_000, "uint16": 60_000,
    "int32": SEED_MODULUS, "uint32": SEED_MODULUS, "int64": SEED_MODULUS, "uint64": SEED_MODULUS,
}


def child_seed(seed: int, k: int) -> int:
    return (seed * 31 + k) % SEED_MODULUS


def message_class(type_name: str):
    """'pkg/Type' (rosidl's Python spelling) -> the generated class."""
    pkg, name = type_name.split("/")
    for kind in ("msg", "action", "srv"):
        try:
            mod = importlib.import_module(f"{pkg}.{kind}")
        except ImportError:
            continue
        if hasattr(mod, name):
            return getattr(mod, name)
        # action and service parts: ScanRegion_Goal -> ScanRegion.Goal
        if "_" in name:
            base, part = name.rsplit("_", 1)
            if hasattr(mod, base) and hasattr(getattr(mod, base), part):
                return getattr(getattr(mod, base), part)
    raise ImportError(type_name)


def sample_value(ros_type: str, seed: int):
    m = re.fullmatch(r"sequence<(.+?)(?:, \d+)?>", ros_type)
    if m:
        return [sample_value(m.group(1), child_seed(seed, 101 + i)) for i in range(2)]
    m = re.fullmatch(r"(.+)\[(\d+)\]", ros_type)
    if m:
        return [sample_value(m.group(1), child_seed(seed, 101 + i)) for i in range(int(m.group(2)))]
    if ros_type in INT_MOD:
        return seed % INT_MOD[ros_type]
    if ros_type in ("float", "double"):
        return float(seed % 1000) + 0.25
    if ros_type == "boolean":
        return seed % 2 == 1
    if ros_type == "octet":
        return bytes([seed % 200])
    if ros_type.startswith("string"):
        return f"s{seed}"
    return sample(message_class(ros_type), seed)


def sample(cls, seed: int):
    """An instance of `cls` with every field set from `seed`."""
    msg = cls()
    for k, (name, ros_type) in enumerate(cls.get_fields_and_field_types().items(), start=1):
        setattr(msg, name, sample_value(ros_type, child_seed(seed, k)))
    return msg


def plain(value):
    """A message or field as plain Python data, for comparison."""
    if hasattr(value, "get_fields_and_field_types"):
        return {n: plain(getattr(value, n)) for n in value.get_fields_and_field_types()}
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, (list, tuple)) or type(value).__name__ == "array":
        return [plain(v) for v in value]
    return value


def diff(got, want, path="msg"):
    """Field paths where `got` and `want` differ (empty when equal)."""
    g, w = plain(got), plain(want)
    out = []

    def walk(a, b, p):
        if isinstance(b, dict):
            for key in b:
                walk(a.get(key) if isinstance(a, dict) else None, b[key], f"{p}.{key}")
        elif isinstance(b, list):
            if not isinstance(a, list) or len(a) != len(b):
                out.append(f"{p}: {a!r} != {b!r}")
                return
            for i, (x, y) in enumerate(zip(a, b)):
                walk(x, y, f"{p}[{i}]")
        elif a != b:
            out.append(f"{p}: {a!r} != {b!r}")

    walk(g, w, path)
    return out
