"""The argparse types of the commands' output paths: each is checked when the command line is
read, before any work, so that a run is never lost to a path it cannot write (argparse then
exits 2 with a message that names the option and the path)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path


def _writable_folder(folder: Path, text: str, what: str) -> None:
    if not folder.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r}: the folder {str(folder)!r} {what}")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{text!r}: the folder {str(folder)!r} is not writable")


def output_file(text: str) -> str:
    """A file the command writes: not a folder, in a folder that exists and is writable."""
    p = Path(text)
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder; give a file name")
    _writable_folder(p.parent if str(p.parent) else Path("."), text, "does not exist; create it first")
    return text


def output_folder(text: str) -> str:
    """A folder the command writes into (made with its parents if missing): not a file, and the
    nearest folder of it that exists is writable."""
    p = Path(text)
    if p.exists() and not p.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a file, not a folder")
    existing = p
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r}: {str(existing)!r} is a file, not a folder")
    _writable_folder(existing, text, "is not a folder")
    return text


def run_folder(text: str) -> str:
    """A finished run folder the command reads and writes into: it exists and is writable."""
    p = Path(text)
    if not p.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is not a folder; give a finished run folder")
    _writable_folder(p, text, "is not a folder")
    return text
