"""What parsing returns: the spec and what the parser had to guess."""

from __future__ import annotations

from dataclasses import dataclass, field

from tailor_warp.spec import AvatarSpec

BACKENDS: tuple[str, ...] = ("rules", "llm")


@dataclass
class ParseResult:
    """A parsed prompt: the spec, the warnings a user should read, and the backend that made it.

    ``backend`` is the one that produced ``spec``: "llm" asked for but unreachable gives "rules"
    here, with a warning saying why.
    """

    spec: AvatarSpec
    warnings: list[str] = field(default_factory=list)
    backend: str = "rules"
