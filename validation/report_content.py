"""What ``turboctl report`` contains: an ordered list of parts, each computing sections.

Each part is ``(key, title, fn)`` with ``fn(quick) -> list[Section]``; the command runs
them in order with a progress bar and renders the result. A part that cannot run on the
plants present is reported as a failed check naming the error, never skipped silently.
"""

from __future__ import annotations

from collections.abc import Callable

from .results import Section, guarded

__all__ = ["report_parts", "build_sections"]


def _seed_part(quick: bool) -> list[Section]:
    from .seed import seed_sections

    seed = seed_sections(quick)
    return [Section("seed", "Seed reproduction", "The toolbox's counterparts of the seed "
                    "paper's figures, each with its claim checked.", subsections=seed)]


def _loops_part(quick: bool) -> list[Section]:
    from .loop_validation import loop_sections

    return loop_sections(quick)


def report_parts() -> list[tuple[str, str, Callable[[bool], list[Section]]]]:
    """The report's parts, in order."""
    return [("loops", "position loops", _loops_part),
            ("seed", "seed reproduction", _seed_part)]


def build_sections(quick: bool = False, progress=None) -> list[Section]:
    """Run every part; a part that raises becomes a section with one failed check."""
    sections: list[Section] = []
    for key, title, fn in report_parts():
        sections.extend(guarded(key, title, lambda fn=fn: fn(quick)))
        if progress:
            progress(title)
    return sections
