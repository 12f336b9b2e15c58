"""The corpus of malformed trees in bad_trees: each case writes its expected errors in ``# expect:`` lines.

A case may be a file that is not UTF-8 text (binary, Latin-1, UTF-16): its ``# expect:`` lines are read
from its bytes, as UTF-16 where it starts with a UTF-16 byte-order mark, else as UTF-8 with the bytes
that are not replaced.
"""

import codecs
from pathlib import Path

BAD = Path(__file__).parent / "bad_trees"


def corpus_text(path: Path) -> str:
    """The text of a corpus file, however it is encoded, for finding its ``# expect:`` lines."""
    data = path.read_bytes()
    if data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        return data.decode("utf-16")
    return data.decode("utf-8", errors="replace")


def expectations(path: Path) -> list[str]:
    """The messages a corpus file expects, one per ``# expect:`` line."""
    return [line.split("# expect:", 1)[1].strip() for line in corpus_text(path).splitlines() if "# expect:" in line]


CASES = sorted(p for p in BAD.glob("*.yaml") if expectations(p))
