"""Run tutorial code when the docs build, and show its output and pictures.

A small Sphinx extension, so that every number and picture in a tutorial is
computed by the build rather than pasted in.  Within one document the code
blocks share a namespace, like the cells of a notebook, run in order.

``.. tutorial-run::``
    Runs its content; shows the code (unless ``:hide-code:``), what it
    printed (unless ``:hide-output:``) and every figure passed to ``show``.
    An exception fails the build (an error, which ``-W`` makes fatal).

``show(figure, alt="")``
    Available to the code: saves a matplotlib figure and puts it in the page
    after the block.

``.. tutorial-file:: NAME``
    Writes its content to the file ``NAME`` in the document's directory
    (below) and shows it, captioned with its name; the language of the
    highlighting is ``:language:``, else guessed from the suffix.  A script
    a later block runs, or a CI job's YAML, is then shown as it was used.

``.. tutorial-shell::``
    Runs its content with ``bash`` in the document's directory and shows
    the script and what it printed (stdout and stderr, as a terminal
    would).  ``geoml-math`` and ``python`` there are the interpreter
    building the docs (``python -m geoml_math``), whatever the ``PATH``.
    ``:status: N`` checks the exit status (anything else fails the build)
    and shows it; without it a status other than 0 fails the build.

``:tutorial-value:`expression```
    Evaluates an expression in the document's namespace and puts its
    ``str`` in the text (format it in the expression: ``f"{x:.2f}"``).

Code runs in a fresh temporary directory per document, so files a tutorial
writes go nowhere near the sources and print as short names; a ``fixtures``
link in it points to the repository's ``fixtures/`` (the repository being the
``tutorial_run_root`` config value, by default the parent of the docs
directory), so ``fixtures/real/...`` paths work.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import tempfile
import traceback
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.directives.code import container_wrapper
from sphinx.util.docutils import SphinxDirective

_KEY = "tutorial_run_namespace"


def _image_dir(env) -> Path:
    # Beside the doctrees, as matplotlib's plot directive does: outside the
    # source tree, inside the build.
    return Path(env.doctreedir).parent / "tutorial_images"


def _namespace(env) -> dict:
    """The current document's namespace (temp_data is per document)."""
    ns = env.temp_data.get(_KEY)
    if ns is None:
        cwd = Path(tempfile.mkdtemp(prefix="tutorial-"))
        root = Path(env.config.tutorial_run_root or Path(env.srcdir).parent)
        if (root / "fixtures").is_dir():
            (cwd / "fixtures").symlink_to(root / "fixtures", target_is_directory=True)
        ns = {"__name__": "__tutorial__", "_cwd": cwd, "_figures": []}
        env.temp_data[_KEY] = ns
        env.temp_data[_KEY + "_count"] = 0

        def show(figure, alt=""):
            ns["_figures"].append((figure, alt))

        ns["show"] = show
    return ns


@contextlib.contextmanager
def _in_root(env):
    old = os.getcwd()
    os.chdir(_namespace(env)["_cwd"])
    try:
        yield
    finally:
        os.chdir(old)


class TutorialRun(SphinxDirective):
    has_content = True
    option_spec = {
        "hide-code": directives.flag,
        "hide-output": directives.flag,
        "width": directives.unchanged,
    }

    def run(self):
        env = self.env
        ns = _namespace(env)
        code = "\n".join(self.content)
        ns["_figures"] = []
        out = io.StringIO()
        try:
            with _in_root(env), contextlib.redirect_stdout(out):
                exec(compile(code, f"<{env.docname}:{self.lineno}>", "exec"), ns)
        except Exception:
            raise self.error(
                f"tutorial code failed:\n{code}\n\n{traceback.format_exc()}"
            ) from None
        result = []
        if "hide-code" not in self.options:
            block = nodes.literal_block(code, code, language="python")
            result.append(block)
        text = out.getvalue()
        if text.strip() and "hide-output" not in self.options:
            shown = nodes.literal_block(text, text, language="none")
            shown["classes"].append("tutorial-output")
            result.append(shown)
        result += self._figures(ns)
        return result

    def _figures(self, ns):
        env = self.env
        figures, ns["_figures"] = ns["_figures"], []
        if not figures:
            return []
        folder = _image_dir(env) / env.docname
        folder.mkdir(parents=True, exist_ok=True)
        doc_dir = Path(env.srcdir, env.docname).parent
        found = []
        for figure, alt in figures:
            count = env.temp_data[_KEY + "_count"] = env.temp_data[_KEY + "_count"] + 1
            path = folder / f"figure-{count}.png"
            figure.savefig(path, dpi=100)
            uri = os.path.relpath(path, doc_dir).replace(os.sep, "/")
            image = nodes.image(uri=uri, alt=alt or f"figure {count}")
            if "width" in self.options:
                image["width"] = self.options["width"]
            found.append(image)
        return found


#: Highlighting by suffix for ``tutorial-file``.
_LANGUAGES = {".py": "python", ".sh": "bash", ".yml": "yaml", ".yaml": "yaml"}
#: How long a ``tutorial-shell`` script may run, in seconds.
SHELL_TIMEOUT = 600


class TutorialFile(SphinxDirective):
    required_arguments = 1
    has_content = True
    option_spec = {"language": directives.unchanged}

    def run(self):
        name = self.arguments[0]
        text = "\n".join(self.content) + "\n"
        path = Path(_namespace(self.env)["_cwd"], name)
        if not path.resolve().is_relative_to(
            Path(_namespace(self.env)["_cwd"]).resolve()
        ):
            raise self.error(f"tutorial-file {name!r} is outside the document's folder")
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        language = self.options.get("language") or _LANGUAGES.get(path.suffix, "none")
        block = nodes.literal_block(text, text, language=language)
        return [container_wrapper(self, block, name)]


def _tool_folder(cwd: Path) -> Path:
    """A folder of ``geoml-math`` and ``python`` scripts running this Python."""
    folder = cwd / ".tutorial-bin"
    if not folder.is_dir():
        folder.mkdir()
        for name, argv in (("geoml-math", "-m geoml_math "), ("python", "")):
            tool = folder / name
            tool.write_text(f'#!/bin/sh\nexec "{sys.executable}" {argv}"$@"\n')
            tool.chmod(0o755)
    return folder


class TutorialShell(SphinxDirective):
    has_content = True
    option_spec = {"status": directives.nonnegative_int}

    def run(self):
        cwd = Path(_namespace(self.env)["_cwd"])
        script = "\n".join(self.content) + "\n"
        env = dict(os.environ, PYTHONUNBUFFERED="1", COLUMNS="100")
        env["PATH"] = f"{_tool_folder(cwd)}{os.pathsep}{env.get('PATH', '')}"
        try:
            done = subprocess.run(
                ["bash", "-c", script],
                cwd=cwd,
                env=env,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                text=True,
                timeout=SHELL_TIMEOUT,
            )
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise self.error(f"tutorial shell failed:\n{script}\n{exc}") from None
        expected = self.options.get("status", 0)
        if done.returncode != expected:
            raise self.error(
                f"tutorial shell exited {done.returncode}, not {expected}:\n"
                f"{script}\n{done.stdout}"
            )
        text = done.stdout.rstrip("\n")
        if "status" in self.options:
            text += f"\n(exit status {done.returncode})"
        result = [nodes.literal_block(script, script, language="bash")]
        if text.strip():
            shown = nodes.literal_block(text, text, language="none")
            shown["classes"].append("tutorial-output")
            result.append(shown)
        return result


def tutorial_value(name, rawtext, text, lineno, inliner, options=None, content=None):
    env = inliner.document.settings.env
    ns = _namespace(env)
    try:
        with _in_root(env):
            value = eval(text, ns)
    except Exception as exc:
        msg = inliner.reporter.error(
            f"tutorial value {text!r} failed: {type(exc).__name__}: {exc}",
            line=lineno,
        )
        return [inliner.problematic(rawtext, rawtext, msg)], [msg]
    return [nodes.Text(str(value))], []


def setup(app):
    app.add_config_value("tutorial_run_root", "", "env", types=[str])
    app.add_directive("tutorial-run", TutorialRun)
    app.add_directive("tutorial-file", TutorialFile)
    app.add_directive("tutorial-shell", TutorialShell)
    app.add_role("tutorial-value", tutorial_value)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
