"""Reading recordings: a rosbag2 directory (metadata.yaml + .mcap or .db3)
or a bare .mcap file, with every way a recording can be bad turned into one
:class:`BadRecording` error that says what is wrong."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


class BadRecording(Exception):
    """The recording cannot be read: missing, truncated, corrupt or of a
    schema this environment does not know."""


@dataclass
class Topic:
    name: str
    type_name: str
    count: int
    qos: list


def _reader(path: Path):
    from rosbags.rosbag2 import Reader

    if path.is_file() and path.suffix == ".mcap":
        if (path.parent / "metadata.yaml").is_file():
            path = path.parent
        else:
            raise BadRecording(
                f"{path}: a bare MCAP file without the rosbag2 metadata.yaml next to it; "
                "pass the recording's directory"
            )
    if not path.exists():
        raise BadRecording(f"{path}: no such recording")
    if not (path / "metadata.yaml").is_file():
        raise BadRecording(f"{path}: not a rosbag2 recording (no metadata.yaml)")
    return Reader(path)


class Recording:
    """An open recording; use as a context manager."""

    def __init__(self, path: Path | str):
        from rosbags.rosbag2 import ReaderError

        self.path = Path(path)
        self._reader = _reader(self.path)
        try:
            self._reader.open()
        except (ReaderError, ValueError, KeyError, OSError, EOFError) as e:
            raise BadRecording(f"{self.path}: cannot open: {e}") from None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        try:
            self._reader.close()
        except Exception:  # noqa: BLE001 - closing a broken file
            pass

    def topics(self) -> list[Topic]:
        return [
            Topic(c.topic, c.msgtype, c.msgcount, list(getattr(c.ext, "offered_qos_profiles", []) or []))
            for c in self._reader.connections
        ]

    def messages(self, topics=None):
        """(topic, type name, timestamp ns, raw CDR bytes) in time order."""
        from rosbags.rosbag2 import ReaderError

        conns = [c for c in self._reader.connections if topics is None or c.topic in topics]
        try:
            for conn, stamp, data in self._reader.messages(connections=conns):
                yield conn.topic, conn.msgtype, stamp, bytes(data)
        except (ReaderError, ValueError, KeyError, OSError, EOFError, IndexError) as e:
            raise BadRecording(f"{self.path}: truncated or corrupt: {e}") from None
        except Exception as e:  # the MCAP parser's own errors
            if type(e).__module__.startswith(("rosbags", "zstandard", "struct", "lz4")) or "struct" in str(type(e)):
                raise BadRecording(f"{self.path}: truncated or corrupt: {e}") from None
            raise

    def decoded(self, topic: str, store=None):
        """The messages of one topic decoded with the rosbags typestore
        (no rclpy needed): a list of (timestamp ns, message)."""
        from .types import typestore

        store = store or typestore()
        out = []
        for _, type_name, stamp, data in self.messages([topic]):
            try:
                out.append((stamp, store.deserialize_cdr(data, type_name)))
            except KeyError:
                raise BadRecording(f"{self.path}: unknown schema {type_name} on {topic}") from None
            except Exception as e:  # noqa: BLE001 - garbage bytes
                raise BadRecording(f"{self.path}: a {type_name} on {topic} does not decode: {e}") from None
        return out
