"""LaTeX out of data, in one place: every string from data or paths that reaches a ``.tex`` goes through
``escape`` (or ``href`` for a link), and ``compile_pdf`` runs pdflatex without shell escape, reading and writing
only below the report's folder."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path
from urllib.parse import quote

_SPECIAL = {"\\": r"\textbackslash{}", "{": r"\{", "}": r"\}", "$": r"\$", "&": r"\&", "#": r"\#", "^": r"\^{}",
            "_": r"\_", "%": r"\%", "~": r"\textasciitilde{}", "<": r"$<$", ">": r"$>$"}
_PATTERN = re.compile("|".join(re.escape(c) for c in _SPECIAL))
PASSES = 2          # pdflatex runs: the second resolves cross-references ("Table ??" after one)
TIMEOUT_S = 120     # per pass


class TexError(RuntimeError):
    """pdflatex failed; the ``.tex`` is written."""


def escape(text: object) -> str:
    """``text`` as literal LaTeX: every special character (``\\ { } $ & # ^ _ % ~ < >``) printed, none
    interpreted."""
    return _PATTERN.sub(lambda m: _SPECIAL[m.group(0)], str(text))


def href(path: Path | str) -> str:
    """A hyperlink to a local file, its visible text escaped and its URL percent-encoded."""
    url = "file://" + quote(str(Path(path).resolve()), safe="/")
    return rf"\href{{{url.replace('%', chr(92) + '%')}}}{{\texttt{{{escape(path)}}}}}"


def compile_pdf(tex: Path) -> str | None:
    """Compile ``tex`` in its folder with pdflatex, twice (``PASSES``), with ``-no-shell-escape`` and paranoid
    file access (``openin_any``/``openout_any`` = p: no absolute paths, no ``..``). Returns what happened, None
    where pdflatex is not installed; raises ``TexError`` with the log's first error in one line."""
    exe = shutil.which("pdflatex")
    if exe is None:
        return None
    env = {**os.environ, "openin_any": "p", "openout_any": "p", "shell_escape": "f"}
    for _ in range(PASSES):
        r = subprocess.run([exe, "-no-shell-escape", "-interaction=nonstopmode", "-halt-on-error", tex.name],
                           cwd=tex.parent, capture_output=True, text=True, timeout=TIMEOUT_S, env=env)
        if r.returncode != 0:
            first = next((line for line in r.stdout.splitlines() if line.startswith("!")), "see the log")
            raise TexError(f"pdflatex failed on {tex}: {first} (log: {tex.with_suffix('.log')})")
    return f"compiled {tex.with_suffix('.pdf')}"
