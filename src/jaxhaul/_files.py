"""Reading a user's files (configs, descriptions, tables): one place that turns what can go
wrong with a file into a message naming it."""

from pathlib import Path


def read_text(path: str | Path, what: str) -> str:
    """The UTF-8 text of `path`, or a ValueError naming `what` and the file and saying what is
    wrong: missing, a folder, unreadable, or not UTF-8 text."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"{what} not found: {path}")
    if path.is_dir():
        raise ValueError(f"{what} {path} is a folder, not a file")
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"{what} {path} is not UTF-8 text (byte {e.object[e.start]:#04x} at "
                         f"offset {e.start}); save it as UTF-8") from e  # fmt: skip
    except OSError as e:
        raise ValueError(f"{what} {path} cannot be read: {e.strerror or e}") from e
